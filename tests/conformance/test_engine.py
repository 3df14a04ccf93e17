"""The conformance suite: what any engine behind ``sim.engine`` must do, run on each.

Each test takes the ``engine`` fixture (``tests/conftest.py``: every name in
``bus_schema.sim.ENGINES``) and drives the engine-neutral world, the behaviors and the tutor
on it, as the simulator service does: objects spawned at rest, each behavior on a fixed
placement giving the effect a person would expect, refusals before anything moves, the same
calls giving the same poses bit for bit, bad input refused by name. docs/engines.md says how
to add an engine to it.
"""

from __future__ import annotations

import numpy as np
import pytest

from sim.engine import EngineError, engine_name, make_engine
from sim.interaction import perform
from sim.objects import SpecError, load_catalogue
from sim.world import UnknownObject, World

CATALOGUE = load_catalogue()


@pytest.fixture(scope="module")
def world(engine):
    w = World(seed=0, engine=engine)
    yield w
    w.close()


def interact(world, name, x, y, behavior, yaw=0.0):
    world.reset(0)
    oid = world.spawn(CATALOGUE[name], x, y, yaw)
    world.settle(1.0)
    return oid, perform(world, oid, behavior)


def test_every_catalogue_object_is_spawned_and_comes_to_rest_where_it_was_put(world):
    for k, (name, spec) in enumerate(CATALOGUE.items()):
        world.reset(0)
        x, y = -0.32 + 0.02 * (k % 3), -0.1 + 0.1 * (k % 3)
        oid = world.spawn(spec, x, y, 0.3)
        world.settle(2.0)
        assert world.resting(), name
        pos, _ = world.pose(oid)
        assert np.hypot(pos[0] - x, pos[1] - y) < 0.003, name
        lo, hi = world.aabb(oid)
        assert lo[2] == pytest.approx(-0.05, abs=0.004), name  # standing on the table top
        assert hi[2] - lo[2] == pytest.approx(spec.extents[2], abs=0.004), name


@pytest.mark.parametrize(
    ("name", "behavior", "effect", "axis", "sign"),
    [
        ("box-cube", "push-left", "moved-left", 1, -1),
        ("box-cube", "push-right", "moved-right", 1, 1),
        ("box-cube", "push-forward", "moved-forward", 0, -1),
        ("box-cube", "pull", "pulled", 0, 1),
    ],
)
def test_a_box_pushed_moves_the_way_it_was_pushed(world, name, behavior, effect, axis, sign):
    oid, outcome = interact(world, name, -0.28, 0.10, behavior)
    assert outcome.label == effect, outcome.result.reason
    assert sign * outcome.moved[axis] > 0.08
    assert outcome.result.reached and world.on_table(oid)


def test_a_can_top_grasped_is_lifted_in_the_hand(world):
    oid, outcome = interact(world, "cylinder-can", -0.30, 0.05, "top-grasp", yaw=0.3)
    assert outcome.label == "grasped" and outcome.result.closed_on_object
    assert world.held == oid and outcome.moved[2] > 0.06


@pytest.mark.parametrize("y", [-0.10, 0.12])
def test_a_can_side_grasped_is_lifted_in_the_hand(world, y):
    oid, outcome = interact(world, "cylinder-can", -0.28, y, "side-grasp", yaw=0.3)
    assert outcome.label == "grasped" and outcome.result.closed_on_object
    assert world.held == oid and outcome.moved[2] > 0.06


def test_an_object_too_wide_for_the_hand_is_touched_and_left(world):
    oid, outcome = interact(world, "box-big", -0.30, 0.05, "top-grasp", yaw=0.2)
    assert outcome.label == "no-change" and "too wide" in outcome.result.reason
    assert not outcome.result.closed_on_object and world.held is None


def test_what_no_hand_reaches_is_refused_before_the_arm_moves(world):
    world.reset(0)
    oid = world.spawn(CATALOGUE["box-cube"], -0.60, 0.10)
    world.settle(1.0)
    joints = world.joint_angles()
    outcome = perform(world, oid, "push-left")
    assert outcome.label == "no-change" and "out of reach" in outcome.result.reason
    now = world.joint_angles()
    assert max(abs(now[k] - joints[k]) for k in joints) < 0.01
    assert np.linalg.norm(outcome.moved) < 0.002


def test_a_push_off_the_table_is_not_started(world):
    oid, outcome = interact(world, "ball-tennis", -0.28, -0.25, "push-left")
    assert outcome.label == "no-change" and "no room on the table" in outcome.result.reason
    assert not outcome.result.touched


def test_the_same_seed_and_calls_give_the_same_poses_bit_for_bit(world):
    runs = []
    for _ in range(2):
        oid, outcome = interact(world, "box-brick", -0.30, 0.02, "push-right", yaw=0.2)
        runs.append((np.asarray(outcome.result.samples), world.pose(oid), world.joint_angles()))
    (s1, (p1, o1), j1), (s2, (p2, o2), j2) = runs
    assert np.array_equal(s1, s2) and np.array_equal(p1, p2) and np.array_equal(o1, o2)
    assert j1 == j2


def test_bad_input_is_refused_by_name(world):
    world.reset(0)
    with pytest.raises(UnknownObject, match="no object 7"):
        world.pose(7)
    with pytest.raises(ValueError, match="behavior must be one of"):
        from sim.behaviors import act

        oid = world.spawn(CATALOGUE["box-cube"], -0.3, 0.0)
        act(world, oid, "juggle")
    with pytest.raises(SpecError, match="mass"):
        type(CATALOGUE["box-cube"])(name="bad", shape="box", size=(0.1, 0.1, 0.1), mass=-1)


def test_an_unknown_engine_is_refused_by_name(monkeypatch):
    with pytest.raises(EngineError, match="engine must be one of"):
        make_engine("bullet3")
    monkeypatch.setenv("AFFORD_ENGINE", "mujoco")
    assert engine_name() == "mujoco"
    assert engine_name("pybullet") == "pybullet"


@pytest.mark.parametrize(
    ("behavior", "axis", "sign", "at"),
    [
        ("tool-push-forward", 0, -1, (-0.30, 0.05)),
        ("tool-push-left", 1, -1, (-0.30, 0.05)),
        ("tool-push-right", 1, 1, (-0.30, -0.05)),
    ],
)
def test_a_box_pushed_with_a_held_pole_moves_the_way_it_was_pushed(world, behavior, axis, sign, at):
    from sim.tool import act_with

    world.reset(0)
    box = world.spawn(CATALOGUE["box-cube"], *at)
    pole = world.spawn(CATALOGUE["cylinder-pole"], -0.25, 0.12 if at[1] < 0 else -0.12)
    world.settle(1.0)
    before = world.pose(box)[0]
    result = act_with(world, box, pole, behavior)
    moved = world.pose(box)[0] - before
    assert result.touched and result.hand, result.reason
    assert sign * moved[axis] > 0.06 and abs(moved[2]) < 0.01, moved
    assert world.held is None  # the tool was put back
    assert np.linalg.norm(world.pose(pole)[0][:2] - [-0.25, 0.12 if at[1] < 0 else -0.12]) < 0.02


def test_a_straight_tool_cannot_pull_and_a_ball_is_no_tool(world):
    from sim.tool import NotATool, act_with

    world.reset(0)
    box = world.spawn(CATALOGUE["box-cube"], -0.30, 0.05)
    ball = world.spawn(CATALOGUE["ball-tennis"], -0.25, -0.12)
    pole = world.spawn(CATALOGUE["cylinder-pole"], -0.20, 0.36)
    with pytest.raises(NotATool, match="a straight tool has no hook"):
        act_with(world, box, pole, "tool-pull")
    with pytest.raises(ValueError, match="behavior must be one of"):
        act_with(world, box, pole, "tool-juggle")
    with pytest.raises(NotATool, match="not a tool"):
        act_with(world, box, ball, "tool-push-left")
    with pytest.raises(NotATool, match="not a tool"):
        act_with(world, box, ball, "tool-pull")  # a ball is no tool at all: that first
