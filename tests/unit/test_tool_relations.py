"""A tool push's features (core.tool_relations): the layout, the relations' geometry on made-up
perceived boxes, and the shipped body schema against fresh dry runs of the arm."""

from __future__ import annotations

import numpy as np
import pytest

from core import tool_relations as tr
from core.features import LAYOUT, SIZE


def perceived(x: float, y: float, dims=(0.06, 0.06, 0.08), theta: float = 0.0) -> np.ndarray:
    """A perceived vector with only its box filled in (the relations read nothing else),
    standing on the table (z = -0.05 in the robot frame)."""
    v = np.zeros(SIZE)
    for name, value in zip(
        ("pos_x", "pos_y", "pos_z", "theta", "dim_x", "dim_y", "dim_z", "presence"),
        (x, y, -0.05 + dims[2] / 2, theta, *dims, 1.0),
        strict=True,
    ):
        v[LAYOUT.index(name)] = value
    return v


def rel(obj, tool, behavior) -> dict[str, float]:
    return dict(zip(tr.RELATIONS, tr.relations(obj, tool, behavior), strict=True))


POLE = perceived(-0.20, 0.36, dims=(0.024, 0.024, 0.30))  # a pole standing where tools wait
STUB = perceived(-0.20, 0.36, dims=(0.03, 0.03, 0.09))


def test_the_layout_names_every_slot_once():
    names = tr.layout()
    assert len(names) == tr.WIDTH == 2 * SIZE + len(tr.RELATIONS)
    assert len(set(names)) == len(names)
    assert names[SIZE] == f"tool.{LAYOUT[0]}" and names[-1] == tr.RELATIONS[-1]
    geometry = [names[k] for k in tr.geometry()]
    assert geometry[:7] == ["pos_x", "pos_y", "pos_z", "theta", "dim_x", "dim_y", "dim_z"]
    assert geometry[7:] == list(tr.RELATIONS)


def test_the_constants_are_the_simulators():
    """The learner's relations and the arm's tool pushes read one set of numbers."""
    from sim import behaviors, tool

    assert (tool.GRIP, tool.FIST_CLEARANCE, tool.CENTRE_PAST) == (
        tr.GRIP, tr.FIST_CLEARANCE, tr.CENTRE_PAST,
    )  # fmt: skip
    assert tool.TOOL_DIRECTIONS == tr.DIRECTIONS
    assert (behaviors.PUSH_TOP, behaviors.MIN_SHIFT, behaviors.PUSH_DISTANCE) == (
        tr.STICK_TOP, tr.MIN_PUSH, tr.PUSH_DISTANCE,
    )  # fmt: skip
    assert (behaviors.GRASP_WIDTH, tool.SLENDER) == pytest.approx((tr.HOLD_WIDTH, tr.SLENDER))
    assert tr.REACH_GRID["pushes"] == tuple(tr.DIRECTIONS)


def test_the_tip_reaches_past_the_centre_by_the_tools_length_less_the_hold():
    near = perceived(-0.30, 0.10)
    long_, short = rel(near, POLE, "tool-push-left"), rel(near, STUB, "tool-push-left")
    assert long_["rel.tool_length"] == pytest.approx(0.30)
    assert long_["rel.tool_thickness"] == pytest.approx(0.024)
    assert long_["rel.tool_reach"] == pytest.approx(0.30 - tr.GRIP)
    assert long_["rel.tip_past_centre"] == pytest.approx(0.27 - (0.03 + tr.FIST_CLEARANCE))
    assert long_["rel.tip_past_far_side"] == pytest.approx(0.27 - (0.06 + tr.FIST_CLEARANCE))
    assert short["rel.tip_past_centre"] < 0 < long_["rel.tip_past_centre"]  # 6 cm: too short
    assert long_["rel.face_overlap"] == 1.0 and 0 <= short["rel.face_overlap"] < 1
    # the fist holds it nearer the body than the object, beside it on the push's far side
    assert long_["rel.fist_x"] > -0.30 and long_["rel.fist_y"] > 0.10
    assert rel(near, POLE, "tool-push-right")["rel.fist_y"] < 0.10


def test_a_turned_box_is_measured_along_the_push_and_across_it():
    box = perceived(-0.30, 0.0, dims=(0.12, 0.04, 0.05))
    turned = perceived(-0.30, 0.0, dims=(0.12, 0.04, 0.05), theta=np.pi / 2)
    left, left_turned = rel(box, POLE, "tool-push-left"), rel(turned, POLE, "tool-push-left")
    assert (left["rel.object_along_push"], left["rel.object_across_push"]) == pytest.approx(
        (0.04, 0.12)
    )
    assert left_turned["rel.object_along_push"] == pytest.approx(0.12)
    assert rel(box, POLE, "tool-push-forward")["rel.object_along_push"] == pytest.approx(0.12)


def test_reach_comes_from_the_body_schema():
    """In front of the chest within the arm's length the best hold is inside a hand's
    reach; at the table's far end, or with the fist behind the shoulders, it is not."""
    inside = rel(perceived(-0.30, 0.05), POLE, "tool-push-left")
    beyond = rel(perceived(-0.75, 0.05), STUB, "tool-push-left")
    assert max(inside["rel.reach_l"], inside["rel.reach_r"]) > 0
    assert inside["rel.reach_hold"] > 0
    assert max(beyond["rel.reach_l"], beyond["rel.reach_r"], beyond["rel.reach_hold"]) < 0
    off_grid = tr.reach_margin(0, "hold", np.array([[-2.0, 0.0]]), 0.04)
    assert off_grid[0] < -1.0  # off the map by more than a metre


def test_what_looks_holdable_is_slender_and_thin_enough_for_the_hand():
    assert tr.holdable(POLE) and tr.holdable(STUB)
    assert not tr.holdable(perceived(-0.3, 0.1, dims=(0.06, 0.06, 0.08)))  # a cube-ish can
    assert not tr.holdable(perceived(-0.3, 0.1, dims=(0.12, 0.30, 0.10)))  # too thick
    unseen = POLE.copy()
    unseen[LAYOUT.index("presence")] = 0
    assert not tr.holdable(unseen) and not tr.holdable(POLE[:-1])


def test_an_unseen_object_or_tool_has_no_relations_and_bad_rows_are_refused():
    unseen = perceived(-0.3, 0.1)
    unseen[LAYOUT.index("presence")] = 0
    assert not tr.relations(unseen, POLE, "tool-push-left").any()
    assert not tr.relations(perceived(-0.3, 0.1), unseen, "tool-push-left").any()
    with pytest.raises(ValueError, match="behavior must be one of"):
        tr.relations(perceived(-0.3, 0.1), POLE, "push-left")
    with pytest.raises(ValueError, match="133 values each"):
        tr.row(np.zeros(SIZE - 1), POLE, "tool-push-left")
    with pytest.raises(ValueError, match="266 values"):
        tr.rows(np.zeros((2, SIZE)), "tool-push-left")
    stored = np.stack([np.concatenate([perceived(-0.3, y), POLE]) for y in (0.0, 0.1)])
    full = tr.rows(stored, "tool-push-right")
    assert full.shape == (2, tr.WIDTH) and np.array_equal(full[:, : 2 * SIZE], stored)


def test_the_shipped_body_schema_matches_fresh_dry_runs_of_the_arm():
    """Grid points on both sides of each map's edge, solved again on a fresh kinematic copy:
    the shipped map's sign is the arm's answer (``python -m sim.body_schema`` rewrites it)."""
    from sim.body_schema import reach_kinds
    from sim.world import TABLE_TOP, World

    xs, ys, heights, sd = tr._reach_map()
    assert sd.shape == (2, 1 + len(tr.REACH_GRID["pushes"]), len(heights), len(xs), len(ys))
    rng = np.random.default_rng(0)
    world = World(seed=0)
    try:
        for hand, side in enumerate(tr.REACH_GRID["hands"]):
            for kind in range(sd.shape[1]):
                grid = sd[hand, kind, 1]
                for sign in (1, -1):  # cells just inside the edge and just outside it
                    cells = np.argwhere(sign * grid > 0)
                    cells = cells[np.abs(grid[tuple(cells.T)]) < 0.025]
                    i, j = cells[rng.integers(len(cells))]
                    point = (xs[i], ys[j], TABLE_TOP + heights[1])
                    assert reach_kinds(world.reach, side, point)[kind] == (sign > 0), (side, kind)
    finally:
        world.close()
