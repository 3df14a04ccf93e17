"""The arm's dry runs (sim.reach), the footprint geometry behaviors plan with, and the
tutor's rules with their margins: small real computations, no physics."""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb
import pytest

from sim import tutor
from sim.arm import FINGERS_DOWN
from sim.engine import ENGINES, make_kinematics
from sim.objects import footprint_extents, footprint_width, load_catalogue
from sim.reach import POSITION_TOLERANCE, STEP, ReachModel
from sim.world import TABLE_TOP

CATALOGUE = load_catalogue()


@pytest.fixture(scope="module")
def reach(engine):
    r = ReachModel(make_kinematics(engine))
    yield r
    r.close()


def test_the_engines_kinematics_agree():
    """The dry runs plan on either engine's copy of the robot: the same URDF gives the
    same tool pose and the same Jacobian at any angles (so the same plans)."""
    copies = {name: make_kinematics(name) for name in ENGINES}
    rng = np.random.default_rng(0)
    try:
        for side in ("r", "l"):
            lo, hi = copies["pybullet"].limits(side)
            assert np.allclose(copies["mujoco"].limits(side), (lo, hi), atol=1e-12)
            for _ in range(20):
                q = rng.uniform(lo, hi)
                (p1, o1), (p2, o2) = (copies[n].tool(side, q) for n in ENGINES)
                assert np.allclose(p1, p2, atol=1e-9)
                assert min(np.abs(np.subtract(o1, o2)).max(), np.abs(np.add(o1, o2)).max()) < 1e-6
                j1, j2 = (copies[n].jacobian(side, q) for n in ENGINES)
                assert np.allclose(j1, j2, atol=1e-9)
    finally:
        for copy in copies.values():
            copy.close()


def test_a_point_in_front_is_reached_and_one_at_the_far_end_is_not(reach):
    near = reach.solve("r", (-0.30, 0.05, TABLE_TOP + 0.04), FINGERS_DOWN)
    assert near.reached(0.1) and near.position_error < POSITION_TOLERANCE
    far = reach.solve("r", (-0.60, 0.0, TABLE_TOP + 0.04), FINGERS_DOWN)
    assert not far.passes() and far.position_error > 0.05
    again = reach.solve("r", (-0.30, 0.05, TABLE_TOP + 0.04), FINGERS_DOWN)
    assert np.array_equal(again.q, near.q)  # the same question, the same answer


def test_a_line_has_a_waypoint_every_step_and_its_way_back_ends_where_it_began(reach):
    start = reach.solve("l", (-0.30, 0.0, TABLE_TOP + 0.04), FINGERS_DOWN)
    line = reach.line("l", start.q, (-0.30, -0.12, TABLE_TOP + 0.04), FINGERS_DOWN)
    gaps = np.linalg.norm(np.diff([start.tool, *line.points], axis=0), axis=1)
    length = np.linalg.norm(line.points[-1] - start.tool)
    assert gaps.max() <= STEP + 1e-9 and len(line.qs) == math.ceil(length / STEP)
    assert line.end.reached(0.3) and max(line.errors) < POSITION_TOLERANCE
    back = line.back()
    assert np.array_equal(back.qs[-1], start.q) and np.allclose(back.points[-1], start.tool)
    assert np.array_equal(line.back(2).qs, [line.qs[0], start.q])  # from the 2nd waypoint


def test_the_parked_hand_is_above_what_perception_takes_for_an_object(reach):
    for side in ("r", "l"):
        tool, _ = reach.tool(side, reach.park(side))
        assert tool[2] - TABLE_TOP > 0.26  # perception's max_height for an object
        assert (tool[1] > 0.2) if side == "r" else (tool[1] < -0.2)  # off to its own side


def test_footprints_of_a_turned_box_and_a_mug_with_its_handle():
    brick = CATALOGUE["box-brick"]  # 0.10 x 0.05
    assert footprint_width(brick, 0.0, 0.0) == pytest.approx(0.10)
    assert footprint_width(brick, 0.0, math.pi / 2) == pytest.approx(0.05)
    assert footprint_width(brick, math.pi / 2, 0.0) == pytest.approx(0.05)
    mug = CATALOGUE["cup-mug"]  # radius 0.04, handle along its +x
    along, against = footprint_extents(mug, 0.0, 0.0)
    assert along == pytest.approx(0.04 + 0.022 + 0.005) and against == pytest.approx(0.04)
    assert footprint_extents(mug, 0.0, math.pi / 2)[0] == pytest.approx(0.04)  # handle aside
    assert footprint_width(CATALOGUE["ball-tennis"], 1.0, 0.3) == pytest.approx(0.07)


UP = (0.0, 0.0, 0.0, 1.0)


def test_the_tutor_moves_and_no_change_either_side_of_its_margin():
    start = np.array([-0.30, 0.0, -0.02])
    kw = {"is_ball": False, "grasp": False, "in_hand": False}
    assert tutor.label(start, UP, start + [0, -0.039, 0], UP, **kw) == "no-change"
    assert tutor.label(start, UP, start + [0, -0.041, 0], UP, **kw) == "moved-left"
    assert tutor.label(start, UP, start + [0.01, 0.15, 0], UP, **kw) == "moved-right"
    assert tutor.label(start, UP, start + [-0.15, 0.02, 0], UP, **kw) == "moved-forward"
    assert tutor.label(start, UP, start + [0.12, 0.0, 0], UP, **kw) == "pulled"
    assert tutor.label(start, UP, start + [0, 0.9, 0], UP, **kw) == "disappeared"


def test_the_tutor_knocked_grasped_and_the_ball_that_is_never_knocked():
    start = np.array([-0.30, 0.0, -0.02])
    fallen = pb.getQuaternionFromEuler((math.pi / 2, 0.0, 0.0))
    rocked = pb.getQuaternionFromEuler((0.3, 0.0, 0.0))
    moved = start + [0, 0.1, 0]
    kw = {"grasp": False, "in_hand": False}
    assert tutor.label(start, UP, moved, fallen, is_ball=False, **kw) == "knocked"
    assert tutor.label(start, UP, moved, rocked, is_ball=False, **kw) == "moved-right"
    assert tutor.label(start, UP, moved, fallen, is_ball=True, **kw) == "moved-right"
    lifted = start + [0, 0, 0.12]
    grasp = {"is_ball": False, "grasp": True}
    assert tutor.label(start, UP, lifted, UP, in_hand=True, **grasp) == "grasped"
    assert tutor.label(start, UP, start, UP, in_hand=True, **grasp) == "no-change"
    assert tutor.label(start, UP, lifted, UP, in_hand=False, **grasp) != "grasped"
