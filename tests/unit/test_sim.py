"""The simulator without the bus: catalogue, robot, the six behaviors and the tutor.

Every effect here comes out of the physics; the tests place objects so that a person
watching would call the effect what the tutor calls it.
"""

from __future__ import annotations

import json
from collections import Counter

import numpy as np
import pybullet as pb
import pytest

from bus_schema import sim as contract
from sim.behaviors import BEHAVIORS, act
from sim.interaction import perform_with
from sim.objects import ObjectSpec, adjectives, load_catalogue, parts
from sim.placements import SHIPPED, TOTAL, clear, fingerprint, placement, placements
from sim.robot_model import HAND_APERTURE
from sim.survey import interaction as interact
from sim.tool import TOOL_BEHAVIORS, NotATool, act_with, plan_tool, tool_shape
from sim.world import World

CATALOGUE = load_catalogue()


@pytest.fixture(scope="module")
def world():
    w = World(seed=0)
    yield w
    w.close()


def test_catalogue_has_35_objects_of_the_four_nouns_and_both_ends_of_each_adjective():
    assert len(CATALOGUE) == 35
    assert set(Counter(s.noun for s in CATALOGUE.values())) == {"box", "cylinder", "ball", "cup"}
    for pair in ("edgy-round", "short-tall", "thin-thick"):
        assert len({adjectives(s)[pair] for s in CATALOGUE.values()}) == 2
    assert adjectives(CATALOGUE["cylinder-pole"]) == {
        "edgy-round": "round",
        "short-tall": "tall",
        "thin-thick": "thin",
    }
    assert adjectives(CATALOGUE["box-big"])["thin-thick"] == "thick"


def test_cups_are_open_and_hollow(world):
    world.reset(0)
    spec = CATALOGUE["cup-mug"]
    oid = world.spawn(spec, -0.3, 0.0)
    world.settle(0.5)
    pos, _ = world.pose(oid)
    top = pos[2] + spec.height / 2
    hit = pb.rayTest(
        (pos[0], pos[1], top + 0.05),
        (pos[0], pos[1], top - spec.height),
        physicsClientId=world.engine.client,
    )[0]
    assert hit[0] == world.get(oid).handle
    assert hit[3][2] < pos[2] - spec.height / 2 + 0.01  # the ray falls to the base: no lid
    assert any(p.shape == "box" for p in parts(CATALOGUE["cup-mug"]))  # handle and walls


def test_robot_has_a_torso_two_seven_dof_arms_and_hands(world):
    arm_joints = [
        n
        for n in world.movable
        if n.startswith("r_") and n.endswith(("pitch", "roll", "yaw", "elbow", "prosup"))
    ]
    assert len(arm_joints) == 7
    assert {"torso_yaw", "torso_pitch", "l_elbow", "r_thumb_slide", "l_fingers_slide"} <= set(
        world.movable
    )
    assert 0.06 < HAND_APERTURE <= 0.1  # about an iCub hand


def test_placements_give_the_thesis_set_size_with_some_out_of_reach():
    ps = placements(CATALOGUE, seed=0)
    assert len(ps) == TOTAL == 413
    assert set(Counter(p.name for p in ps).values()) <= {11, 12}
    assert 0 < sum(not p.reachable for p in ps) < 0.25 * TOTAL
    assert placements(CATALOGUE, seed=0) == ps


# CPU-bound: the 413 placements made afresh, then four of them planned again at their
# neighbours (inverse kinematics, ~200 steps a plan). The suite's 120 s per test was not
# enough on a fresh clone beside two `yes` hogs, a thesis-size main job and a learning
# run (2026-12-21: killed at 120 s in the planning); 600 s is the bound for such a machine.
@pytest.mark.timeout(600)
def test_the_shipped_placements_are_current_and_clear(world):
    """The shipped set was made by today's code and catalogue, and a sample of it is
    clear: the same plans at the neighbours (inside), or no plan at all (beyond)."""
    doc = json.loads(SHIPPED.read_text())
    assert doc["fingerprint"] == fingerprint(), "stale: run `python -m sim.placements`"
    ps = placements(CATALOGUE, seed=0)
    rng = np.random.default_rng(0)
    far = [p for p in ps if not p.reachable]
    for p in [ps[k] for k in rng.choice(len(ps), 3, replace=False)] + far[:1]:
        assert clear(world, CATALOGUE[p.name], p.x, p.y, p.yaw, far=not p.reachable), p
        assert placement(world, CATALOGUE[p.name], 0, ps.index(p), p.index) == p
    other = placement(world, CATALOGUE[ps[5].name], 1, 5, ps[5].index)
    assert other != ps[5]  # another seed, another placement


@pytest.mark.parametrize(
    ("name", "x", "y", "behavior", "expected", "axis", "sign"),
    [
        ("box-cube", -0.28, 0.10, "push-left", "moved-left", 1, -1),
        ("box-cube", -0.28, 0.10, "push-right", "moved-right", 1, 1),
        ("box-cube", -0.28, 0.10, "push-forward", "moved-forward", 0, -1),
        ("box-cube", -0.28, 0.10, "pull", "pulled", 0, 1),
    ],
)
def test_pushes_and_pull_move_the_object_their_way(
    world, name, x, y, behavior, expected, axis, sign
):
    label, result, moved = interact(world, CATALOGUE[name], x, y, behavior)
    assert label == expected
    assert result.reached and result.touched
    assert sign * moved[axis] > 0.10  # most of the 20 cm


@pytest.mark.parametrize("behavior", ["top-grasp", "side-grasp"])
def test_a_small_box_is_grasped_and_lifted(world, behavior):
    label, result, moved = interact(world, CATALOGUE["box-cube"], -0.28, 0.10, behavior)
    assert label == "grasped" and result.closed_on_object
    assert moved[2] > 0.08


def test_a_tall_thin_cylinder_pushed_is_knocked(world):
    label, _, _ = interact(world, CATALOGUE["cylinder-pole"], -0.28, 0.10, "push-left")
    assert label == "knocked"


def test_a_push_that_would_take_the_object_off_the_table_is_not_started(world):
    label, result, moved = interact(world, CATALOGUE["ball-tennis"], -0.28, -0.25, "push-left")
    assert label == "no-change" and "no room on the table" in result.reason
    assert not result.touched and np.linalg.norm(moved) < 0.005


def test_a_wide_box_top_grasped_is_touched_and_left_in_place(world):
    label, result, moved = interact(world, CATALOGUE["box-wide-flat"], -0.28, 0.10, "top-grasp")
    assert label == "no-change" and "too wide for the hand" in result.reason
    assert result.touched and not result.closed_on_object
    assert np.linalg.norm(moved) < 0.01


def test_an_out_of_reach_object_is_no_change_and_the_arm_stays_still(world):
    world.reset(0)
    oid = world.spawn(CATALOGUE["box-cube"], -0.60, 0.10)
    world.settle(1.0)
    joints = world.joint_angles()
    for behavior in BEHAVIORS:
        result = act(world, oid, behavior)
        assert not result.reached and (
            "out of reach" in result.reason or "no room" in result.reason
        )
        now = world.joint_angles()  # the dry run said no: the arm did not move
        assert max(abs(now[k] - joints[k]) for k in joints) < 0.01, behavior
        assert len(result.samples) > 10  # the time course still runs a while
    label, result, moved = interact(world, CATALOGUE["box-cube"], -0.60, 0.10, "push-left")
    assert label == "no-change" and np.linalg.norm(moved) < 0.005


def test_a_grasp_closes_on_the_object_and_holds_it_through_the_lift(world):
    world.reset(0)
    oid = world.spawn(CATALOGUE["cylinder-can"], -0.30, 0.05, 0.3)
    world.settle(1.0)
    z0 = world.pose(oid)[0][2]
    result = act(world, oid, "top-grasp")
    assert result.closed_on_object and world.held == oid
    assert world.pose(oid)[0][2] - z0 > 0.06  # lifted, not slipped
    world.step(240)  # a second later it is still in the hand
    assert world.pose(oid)[0][2] - z0 > 0.06
    act(world, oid, "push-left")  # the next behavior lets go first
    assert world.held is None


def test_a_push_takes_a_hand_that_can_reach_when_the_nearer_one_cannot(world):
    """An object left of the midline pushed right: the left hand approaches from its left
    and pushes it over to the right; reach decides only where no hand can act."""
    label, result, moved = interact(world, CATALOGUE["box-cube-small"], -0.30, -0.10, "push-right")
    assert label == "moved-right" and moved[1] > 0.10
    assert result.hand in ("l", "r") and "out of reach" not in result.reason


@pytest.mark.parametrize(("name", "x", "y", "yaw"), [("box-brick", -0.32, 0.04, 0.2),
                                                      ("cup-mug", -0.30, -0.05, 0.5)])  # fmt: skip
def test_the_same_placement_nudged_each_way_gets_the_same_labels(world, name, x, y, yaw):
    for behavior in BEHAVIORS:
        labels = {
            interact(world, CATALOGUE[name], x + dx, y + dy, behavior, 0, yaw + dyaw)[0]
            for dx, dy, dyaw in ((0, 0, 0), (0.005, 0, 0.05), (-0.005, 0, -0.05), (0, 0.005, 0.05),
                                 (0, -0.005, -0.05))
        }  # fmt: skip
        assert len(labels) == 1, (behavior, labels)


def test_result_carries_a_30hz_pose_time_series(world):
    _, result, _ = interact(world, CATALOGUE["box-cube"], -0.28, 0.10, "push-right")
    times = np.array([s[0] for s in result.samples])
    assert len(result.samples[0]) == 8
    assert np.allclose(np.diff(times[1:]), 1 / 30)  # 30 Hz of sim time
    ys = np.array([s[2] for s in result.samples])
    assert ys[-1] - ys[0] > 0.1  # the push shows in the time course


def test_the_world_is_at_rest_only_after_every_object_stayed_still(world):
    world.reset(0)
    oid = world.spawn(CATALOGUE["box-cube"], -0.30, 0.05)
    assert not world.resting()  # just dropped: not stepped to rest yet
    world.settle(2.0)
    assert world.resting()
    world.advance(240)  # nothing stepped, nothing moved: still at rest
    assert world.resting()
    pb.resetBaseVelocity(
        world.get(oid).handle, (0.0, 0.1, 0.0), (0, 0, 0), physicsClientId=world.engine.client
    )
    world.step()
    assert not world.resting()
    world.place(oid, -0.30, 0.0)  # put down by hand: at rest once stepped so
    assert world.still() and not world.resting()


def test_an_act_leaves_no_object_frozen_on_its_way_to_rest(world):
    """A bottle pushed right leans 20 degrees and creeps back upright, below the still
    speed for 0.1 s: the hand's way home (kinematic once the world is at rest) must not
    freeze it there; one more second of physics after the act's settle moves nothing."""
    world.reset(3)
    oid = world.spawn(CATALOGUE["cylinder-bottle"], -0.2894, -0.0656, -1.0938)
    world.settle(2.0)
    act(world, oid, "push-right")
    world.settle(2.0)
    pos, orn = world.pose(oid)
    world.step(240)
    assert np.linalg.norm(world.pose(oid)[0] - pos) < 0.001
    assert np.hypot(orn[0], orn[1]) < 0.02  # upright (under 2.3 degrees)


def test_the_same_seed_gives_the_same_final_poses_bit_for_bit():
    finals = []
    for _ in range(2):
        w = World(seed=3)
        oid = w.spawn(CATALOGUE["cylinder-can"], -0.3, 0.12, 0.4)
        w.settle(1.0)
        act(w, oid, "push-left")
        finals.append(np.concatenate(w.pose(oid)).tobytes())
        w.close()
    assert finals[0] == finals[1]


def test_custom_primitive_and_mesh_objects_can_be_spawned_and_pushed(world, tmp_path):
    mesh = tmp_path / "wedge.obj"
    mesh.write_text(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\n"
        "f 1 3 2\nf 2 3 4\nf 1 2 6\nf 1 6 5\nf 3 5 6\nf 3 6 4\nf 1 5 3\nf 2 4 6\n"
    )
    spec = ObjectSpec(name="wedge", shape="mesh", path=str(mesh), scale=0.06, mass=0.1)
    label, result, _ = interact(world, spec, -0.28, 0.10, "push-right")
    assert result.touched and label in ("moved-right", "knocked")
    brick = ObjectSpec(name="brick", shape="box", size=(0.05, 0.04, 0.03), mass=0.08)
    label, _, _ = interact(world, brick, -0.28, 0.10, "push-forward")
    assert label == "moved-forward"
    with pytest.raises(ValueError, match="shape"):
        ObjectSpec(name="x", shape="torus")
    with pytest.raises(ValueError, match="mass"):
        ObjectSpec(name="x", shape="sphere", radius=0.03, mass=float("nan"))


def test_unknown_behavior_is_refused(world):
    world.reset(0)
    oid = world.spawn(CATALOGUE["box-cube"], -0.3, 0.1)
    with pytest.raises(ValueError, match="behavior must be one of"):
        act(world, oid, "juggle")
    assert len(BEHAVIORS) == 6


def test_the_committed_urdf_is_what_the_model_generates_in_any_process():
    """Processes load the URDF while others may start: it must never need rewriting."""
    from sim.robot_model import URDF, urdf_text

    assert URDF.read_text() == urdf_text()


def test_a_held_tool_pushes_an_object_the_hand_cannot_reach(world):
    """The pole (20 cm) pushes a small ball at the table's far end left, where the hand's
    own push-left cannot reach it; the tool is stood back where it was taken from."""
    catalogue = load_catalogue()
    label, _, _ = interact(world, catalogue["ball-small"], -0.58, -0.05, "push-left")
    assert label == "no-change"
    world.reset(0)
    ball = world.spawn(catalogue["ball-small"], -0.58, -0.05)
    pole = world.spawn(catalogue["cylinder-pole"], -0.20, 0.36)
    world.settle(2.0)
    outcome = perform_with(world, ball, pole, "tool-push-left")
    assert outcome.label == "moved-left" and outcome.moved[1] < -0.08
    assert outcome.result.reached and outcome.result.touched
    assert world.held is None
    pos, _ = world.pose(pole)
    assert pos[:2] == pytest.approx([-0.20, 0.36], abs=0.005)


def test_a_tool_push_plans_from_the_tools_length(world):
    """A wide box is out of reach of the shorter tools' sweep ("too short"); objects that
    are not sticks are refused as tools before anything moves; the contract's tool pushes
    are the simulator's."""
    catalogue = load_catalogue()
    world.reset(0)
    box = world.spawn(catalogue["box-wide-flat"], -0.30, 0.0)
    world.settle(1.0)
    short = plan_tool(world, box, "tool-push-left", 0.11, 0.06)
    assert not short.hand and short.reason.startswith("the tool is too short")
    ball = world.spawn(catalogue["ball-tennis"], -0.20, 0.36)
    with pytest.raises(NotATool, match="only boxes, cylinders and hooks"):
        act_with(world, box, ball, "tool-push-left")
    assert tool_shape(catalogue["cylinder-pole"]) == (2, 0.2, 0.05)
    with pytest.raises(NotATool, match="too thick"):
        tool_shape(catalogue["box-big"])
    assert contract.TOOL_BEHAVIORS == TOOL_BEHAVIORS


def test_uniform_placements_cover_the_table_in_front_of_the_robot_and_repeat_by_seed():
    from sim import uniform
    from sim.objects import load_catalogue

    catalogue = load_catalogue()
    first = uniform.placements(catalogue, seed=4, total=12)
    assert first == uniform.placements(catalogue, seed=4, total=12)  # the seed decides
    assert first != uniform.placements(catalogue, seed=5, total=12)
    assert len({p.name for p in first}) == 12  # spread over the objects as the margin set
    for p in first:
        half = np.hypot(*catalogue[p.name].extents[:2]) / 2
        assert uniform.UNIFORM_X[0] - 1e-9 <= p.x <= uniform.BODY_X - half + 1e-9
        assert abs(p.y) <= uniform.UNIFORM_Y[1]
    assert any(p.reachable for p in first)
