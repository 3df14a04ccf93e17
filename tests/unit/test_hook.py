"""The hooks (sim/assets/extras.toml) and the pull with one (sim.hook): the shape, the plan's
geometry and refusals, a pull in the physics on both engines, the learner's relations and
what perception's box says of a hook."""

from __future__ import annotations

import numpy as np
import pytest

from core import tool_relations as tr
from core.features import LAYOUT, SIZE
from core.tool_relations import PULL
from sim.hook import hook_shape, plan_pull, pull_height
from sim.interaction import perform_with
from sim.objects import EXTRAS, ObjectSpec, SpecError, load_catalogue, parts
from sim.tool import NotATool, is_hook, is_tool, tool_shape
from sim.world import TABLE_TOP, World

CATALOGUE = load_catalogue()
EXTRA = load_catalogue(EXTRAS)


@pytest.fixture(scope="module")
def world():
    w = World(seed=0)
    yield w
    w.close()


def table(world: World, name: str, x: float, y: float, hook: str = "hook-long"):
    """A fresh table: ``name`` at (x, y) and the hook lying at the table's other side."""
    world.reset(0)
    oid = world.spawn(CATALOGUE[name], x, y)
    tool = world.spawn(EXTRA[hook], -0.20, -0.32 if y >= 0 else 0.32)
    world.settle(1.0)
    return oid, tool


def perceived(dims, x=-0.20, y=0.32) -> np.ndarray:
    v = np.zeros(SIZE)
    names = ("pos_x", "pos_y", "pos_z", "theta", "dim_x", "dim_y", "dim_z", "presence")
    for name, value in zip(names, (x, y, -0.05 + dims[2] / 2, 0.0, *dims, 1.0), strict=True):
        v[LAYOUT.index(name)] = value
    return v


def test_a_hook_is_two_bars_in_its_box_and_an_extra_not_one_of_the_35():
    assert len(CATALOGUE) == 35 and not set(EXTRA) & set(CATALOGUE)
    spec = EXTRA["hook-long"]
    shaft, bar = parts(spec)
    lo = np.min([np.array(p.pos) - p.dims for p in (shaft, bar)], axis=0)
    hi = np.max([np.array(p.pos) + p.dims for p in (shaft, bar)], axis=0)
    assert hi - lo == pytest.approx(spec.size) and lo == pytest.approx(-np.array(spec.size) / 2)
    assert is_hook(spec) and not is_tool(spec) and tool_shape(spec) == (0, 0.30, 0.02)
    assert hook_shape(spec) == pytest.approx((0.26, 0.15, 0.02))
    with pytest.raises(SpecError, match="twice its thickness") as bad:
        ObjectSpec("h", "hook", size=(0.3, 0.03, 0.02))
    assert bad.value.field == "size"


def test_a_pull_with_the_hook_brings_a_far_object_within_the_hands_reach(world):
    """A cube at the far end, beyond every hand behavior (as sim.placements measures it),
    is pulled toward the body; the hook is put back where it lay."""
    from sim.placements import _pattern

    assert not any(hand for hand, _ in _pattern(world, CATALOGUE["box-cube"], -0.56, 0.05, 0))
    cube, hook = table(world, "box-cube", -0.56, 0.05)
    plan = plan_pull(world, cube, EXTRA["hook-long"])
    assert plan.hand and plan.bar in (1, -1) and plan.travel > 0.08
    outcome = perform_with(world, cube, hook, PULL)
    assert outcome.label == "pulled" and outcome.moved[0] > 0.08 and outcome.result.touched
    pos, orn = outcome.after
    assert any(hand for hand, _ in _pattern(world, CATALOGUE["box-cube"], pos[0], pos[1], 0))
    cube, hook = table(world, "box-cube", -0.56, 0.05)  # the world was reset by _pattern
    perform_with(world, cube, hook, PULL)
    assert world.pose(hook)[0][:2] == pytest.approx([-0.20, -0.32], abs=0.005)


def test_the_pull_refuses_what_cannot_pull_and_what_it_cannot_catch(world):
    ball, pole = table(world, "ball-small", -0.56, 0.05)
    pole = world.spawn(CATALOGUE["cylinder-pole"], -0.20, 0.36)
    with pytest.raises(NotATool, match="a straight tool has no hook"):
        perform_with(world, ball, pole, PULL)
    _, hook = table(world, "ball-small", -0.56, 0.05)
    with pytest.raises(NotATool, match="it does not push"):
        perform_with(world, ball, hook, "tool-push-left")
    wide, _ = table(world, "box-wide-flat", -0.50, 0.0, "hook-short")
    assert plan_pull(world, wide, EXTRA["hook-short"]).reason.startswith(
        "the hook is too short across"
    )
    far, _ = table(world, "box-cube", -0.60, 0.0, "hook-short")
    plan = plan_pull(world, far, EXTRA["hook-short"])
    assert not plan.hand and plan.reason


def test_a_tall_thin_object_is_pulled_low_not_to_tip_it():
    """Dragged at height h (the bar's top face), an object of depth w slides before it tips
    while h < w / (2 mu): a squat one at half its height (a push's), a tall thin one lower,
    never below the fist's lowest."""
    squat = pull_height(TABLE_TOP + 0.07, 0.07, 0.02) - TABLE_TOP
    tall = pull_height(TABLE_TOP + 0.16, 0.06, 0.02) - TABLE_TOP
    needle = pull_height(TABLE_TOP + 0.16, 0.04, 0.02) - TABLE_TOP
    assert squat == pytest.approx(0.035) and tall == pytest.approx(0.06 / (2 * tr.TIP_MU) - 0.01)
    assert needle == pytest.approx(tr.LOWEST)


@pytest.mark.parametrize("engine", ["pybullet", "mujoco"])
def test_the_pull_is_the_physics_on_both_engines(engine):
    w = World(seed=0, engine=engine)
    try:
        ball, hook = table(w, "ball-tennis", -0.58, -0.10)
        outcome = perform_with(w, ball, hook, PULL)
        assert outcome.label == "pulled", (engine, outcome.result.reason)
        assert 0.08 < outcome.moved[0] < 0.30
    finally:
        w.close()


def test_what_perception_sees_of_a_hook_and_its_pull_relations():
    """The hooks' boxes look like hooks, none of the 35's does; a pull's relations read the
    bar's reach past the object's centre line and the fist's past its near side."""
    for name, spec in EXTRA.items():
        assert tr.hooked(perceived(spec.extents)) and not tr.holdable(perceived(spec.extents))
        assert tr.can_do(perceived(spec.extents), PULL) and not tr.can_do(
            perceived(spec.extents), "tool-push-left"
        ), name
    assert not any(tr.hooked(perceived(s.extents)) for s in CATALOGUE.values())
    assert tr.can_do(perceived((0.2, 0.1, 0.1)), PULL) is None  # neither a stick nor a hook
    hook = perceived(EXTRA["hook-long"].extents)
    obj = perceived((0.06, 0.06, 0.08), x=-0.55, y=0.05)
    rel = dict(zip(tr.RELATIONS, tr.relations(obj, hook, PULL), strict=True))
    assert rel["rel.tool_reach"] == pytest.approx(0.30 - tr.GRIP - 0.01)
    assert rel["rel.tip_past_centre"] == pytest.approx(0.15 - (0.03 + tr.SIDE_CLEARANCE + 0.01))
    bar_x = -0.55 - 0.03 - tr.BAR_CLEARANCE - 0.01
    assert rel["rel.tip_past_far_side"] == pytest.approx(bar_x + 0.26 - (-0.52 + 0.05))
    assert rel["rel.fist_x"] == pytest.approx(bar_x + 0.26)
    wide = perceived((0.2, 0.3, 0.05), x=-0.55, y=0.05)
    assert (
        dict(zip(tr.RELATIONS, tr.relations(wide, hook, PULL), strict=True))["rel.tip_past_centre"]
        < 0
    )
