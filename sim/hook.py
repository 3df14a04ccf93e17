"""Pulling with a held hook (thesis 5.1, tool affordances): ``tool-pull``.

A hook (``sim.objects.hook_parts``: an L of two square bars) is put into the hand as a
straight tool is (``sim.tool.take``): held ``GRIP`` m from its shaft's end in a fist, level,
the shaft pointing forward, its bar level and pointing across, toward the object. The pull
is the hand's pull made with the hook, 20 cm toward the body (thesis 3.1.2), shortened by
the arm's reach or the table's near edge as the hand's pulls are:

- the shaft comes down ``SIDE_CLEARANCE`` m beside the object (first on its side nearer the
  table's middle line, the bar pointing outward: the arm reaches less far out), the bar
  ``BAR_CLEARANCE`` m beyond the object's far side, reaching past its centre line by
  ``CENTRE_PAST`` at least (a narrower hook is "too short across"), as high as a push's
  stick, or lower where a pull there would tip the object (``pull_height``); the fist at the
  shaft's end must stand ``FIST_CLEARANCE`` before the object's near side (a shorter shaft
  is "too short");
- the fist comes in from the parked arm to above that point by a posture move checked to
  keep the shaft, the bar, the fist and the arm clear of the object, then straight down,
  then pulls along the robot's x toward the body; the arm goes back the way it came and
  parks, and the hook is put back where it was taken from.

The hand that can do it first: the nearer one (the object's side), then the other; each with
the shaft on the object's inner side, then its outer side. A
straight tool has no bar to pull with (``sim.tool.act_with`` refuses it by name), and a
hook does not push. Nothing here reads a label; the effect is the physics'.
"""

from __future__ import annotations

import numpy as np

from core.tool_relations import (  # the hold's geometry, shared with the learner's relations
    BAR_CLEARANCE,
    CENTRE_PAST,
    FIST_CLEARANCE,
    GRIP,
    SIDE_CLEARANCE,
    bar_height,
)
from sim.arm import FINGERS_DOWN
from sim.behaviors import MIN_SHIFT, PUSH_DISTANCE
from sim.clearance import half_extents, nearer_hand, push_room
from sim.objects import ObjectSpec
from sim.tool import TOOL_TURN, ToolPlan, _over, shortened, stroke
from sim.world import TABLE_TOP, World

TOWARD_BODY = np.array([1.0, 0.0, 0.0])  # robot frame: x backward


def hook_shape(spec: ObjectSpec) -> tuple[float, float, float]:
    """(reach, span, thickness) of a hook, m: from the fist to the bar's axis, from the
    shaft's axis to the bar's tip, the bars' thickness."""
    length, span, thick = spec.size
    return length - GRIP - thick / 2, span - thick / 2, thick


def pull_height(top: float, depth: float, thick: float) -> float:
    """The bar's axis height (m, robot frame) for an object whose top is at ``top`` and whose
    footprint is ``depth`` m along the pull: ``core.tool_relations.bar_height`` (the rule the
    learner's relations read too), as low as not to tip it."""
    return TABLE_TOP + float(bar_height(top - TABLE_TOP, depth, thick))


def plan_pull(world: World, oid: int, spec: ObjectSpec) -> ToolPlan:
    """The dry-run plan of pulling object ``oid`` with the hook ``spec`` (module docstring):
    the first hand whose dry run gets the hook down around the object and pulls it at
    least ``MIN_SHIFT``; ``hand`` empty and ``reason`` saying why when none can."""
    reach, span, thick = hook_shape(spec)
    pos, _ = world.pose(oid)
    _, hi = world.aabb(oid)
    half = half_extents(world, oid)
    z = pull_height(hi[2], 2 * half[0], thick)
    beside = half[1] + SIDE_CLEARANCE + thick / 2  # the shaft's axis from the centre line
    if span - beside < CENTRE_PAST:
        need = beside + CENTRE_PAST + thick / 2
        return ToolPlan("", reason=f"the hook is too short across: its bar spans "
                        f"{span + thick / 2:.2f} m, {need:.2f} m needed")  # fmt: skip
    bar_x = pos[0] - half[0] - BAR_CLEARANCE - thick / 2
    if bar_x + reach < pos[0] + half[0] + FIST_CLEARANCE:
        need = 2 * half[0] + BAR_CLEARANCE + thick / 2 + FIST_CLEARANCE
        return ToolPlan("", reason=f"the hook is too short: it reaches {reach:.2f} m, "
                        f"{need:.2f} m needed")  # fmt: skip
    longest = float(min(PUSH_DISTANCE, push_room(pos, half, TOWARD_BODY[:2]) + BAR_CLEARANCE))
    if longest < BAR_CLEARANCE + MIN_SHIFT:
        return ToolPlan("", reason="no room on the table to pull it")
    first = nearer_hand(world, oid)
    inner = 1 if pos[1] >= 0 else -1  # the bar pointing out: the shaft on the table's inner side
    failure = "the hook's approach is out of reach of both hands"
    for side, bar in [
        (h, b) for h in (first, "l" if first == "r" else "r") for b in (inner, -inner)
    ]:
        at = np.array([bar_x + reach, pos[1] - bar * beside, z])  # the fist's tool point
        pre = _over(world, side, at, z, oid, reach, thick, bar * span)
        if pre is None:
            continue
        down = world.reach.line(side, pre.q, at, FINGERS_DOWN)
        if not down.end.reached(TOOL_TURN):
            continue
        failure = "pull out of reach: no hand can move the hook far enough"
        made = stroke(world, side, down.end.q, at, TOWARD_BODY, longest, BAR_CLEARANCE)
        if made is None:
            continue
        line, travel = made
        plan = ToolPlan(side, pre.q, {"down": down, "push": line}, reach, travel, bar=bar)
        plan.reason = shortened("pull", travel, longest)
        return plan
    return ToolPlan("", reason=failure)
