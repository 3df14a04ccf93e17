"""The six behaviors of thesis 3.1.2, closed-loop on the object's current pose.

Each behavior is planned before the arm moves, then carried out; nothing here reads the
tutor's label or a learner's score, and nothing decides an outcome: the effect is whatever
the physics makes of the motion. What the plan does decide, so that the same object at
nearly the same place gets the same motion:

- **Reach** (thesis 3.2, footnote 1 of 3.4.1: what the robot cannot reach does not change).
  Every point of the path is checked first by a dry run of the arm's IK (``sim.reach``);
  when no hand reaches it, the arm stays still and ``Result.reason`` says why.
- **The hand.** Pushes (3.1.2: "the hand of iCub that is closer to the object is selected")
  take the hand that can carry the push furthest with reach to spare and, of two that
  can, the one further from its limits (the smaller orientation error in the dry run);
  on a tie, the hand on the side the push comes from (a push to the right starts at the
  object's left, where the left arm is; push-forward and pull: the nearer hand). Grasps
  take the nearer hand that reaches, else the other. So reach decides an outcome only
  where no hand can act.
- **Pushes** move the closed hand at one height (half the object's height, within the
  pads' reach of the table) along the line through the object's centre, 20 cm in the push
  direction (3.1.2), shortened where the arm's reach or the table's edge ends first; a push
  too short to move the object clearly is not started.
- **Grasps** (3.1.2: the hand moves to the object until it touches it, then closes): the
  hand closes around the object only where it fits between the open pads with a clearance
  on each side (3.4.1, footnote 1: "iCub cannot properly grasp objects larger than its
  hand"); a closed hand holds what it closed on (``World.hold``) through the lift. An object
  too wide for the hand is touched (the hand comes down on it, or against it, and stops)
  and left in place.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from bus_schema.sim import BEHAVIORS
from sim.arm import FINGERS_DOWN, FINGERS_FORWARD, Arm
from sim.clearance import (
    Way,
    half_extents,
    line_clear,
    nearer_hand,
    object_box,
    push_room,
    sweep_clear,
    way_in,
    width_across,
)
from sim.episode import Result, let_go_first, run_motion
from sim.geometry import quat_from_euler, yaw_of
from sim.reach import POSITION_TOLERANCE, VIA_TOLERANCE, Line
from sim.robot_model import FINGER, HAND_APERTURE
from sim.world import TABLE_TOP, World

PUSH_DISTANCE = 0.20  # m, thesis 3.1.2
MIN_SHIFT = 0.08  # m: a push that would move the object less than this is not started
RESERVE = 0.03  # m of reach a push keeps beyond its end (the arm is softest at its limits)
PUSH_TOP = 0.06  # m above the table: the highest a push is made
PUSH_CLEARANCE = 0.05  # m from the object's side to the fist's centre as it comes down
LIFT = 0.12  # m a grasped object is lifted
LIFT_MIN = 0.06  # m: or as high as the arm reaches there, if that is at least this
GRIP_CLEARANCE = 0.0075  # m between each open pad and the object, at least, to grasp it
GRASP_WIDTH = HAND_APERTURE - 2 * GRIP_CLEARANCE  # m: the widest object the hand grasps
PUSH_TURN = 0.35  # rad: orientation error a fist may have (its pads still push flat)
GRASP_TURN = 0.15  # rad: orientation error a grasping hand may have
TRAVEL_SPEED = 0.8  # m/s of the hand in free space
APPROACH_SPEED = 0.4  # m/s down to the approach point of a grasp (it stops on touch)
FIST_DESCENT = 0.2  # m/s down beside an object to push it (gently: a touch, not a blow)
PUSH_SPEED = 0.15  # m/s while pushing or pulling (slowly: the outcome is the push, not a blow)
GRASP_SPEED = 0.2  # m/s closing in (side grasp) and lifting
FIST_MARGIN = 0.035  # m a posture move keeps the fist's tool point from an object
HAND_MARGIN = 0.065  # m, the same for the open hand (the pads stand 5 cm out)
# Directions in the robot frame (x backward, y right): left is -y, forward is -x.
DIRECTIONS = {
    "push-left": (0.0, -1.0),
    "push-right": (0.0, 1.0),
    "push-forward": (-1.0, 0.0),
    "pull": (1.0, 0.0),
}


def _hands(first: str, only: str | None) -> tuple[str, ...]:
    if only is not None:
        return (only,)
    return (first, "l" if first == "r" else "r")


@dataclasses.dataclass
class _Plan:
    """A behavior's path, planned by the dry run: the hand, its orientation, its way in from
    the parked posture to over the approach point (``Way``) and the planned lines
    (``sim.reach.Line``) by name: ``down`` (to the object, or before it), ``in`` (side
    grasp: up to it), ``push`` and ``lift``. ``hand`` is empty when no hand can do it."""

    hand: str
    orn: tuple
    way: Way | None = None
    lines: dict[str, Line] = dataclasses.field(default_factory=dict)
    grasp: bool = True
    travel: float = 0.0
    reason: str = ""


def act(world: World, oid: int, behavior: str, hand: str | None = None, on_sample=None) -> Result:
    """Run one behavior on object ``oid``; returns its Result (the world is left as it ends).

    ``hand`` ('r' or 'l') forces that hand; by default the plan picks it (module docstring).
    A held object is let go of (and left to settle) first."""
    if behavior not in BEHAVIORS:
        raise ValueError(f"behavior must be one of {BEHAVIORS}, got {behavior!r}")
    if hand not in (None, "r", "l"):
        raise ValueError(f"hand must be 'r', 'l' or None, got {hand!r}")
    world.get(oid)  # an unknown object is refused before anything moves
    let_go_first(world)
    plan = make_plan(world, oid, behavior, hand)
    result = Result(behavior, oid, plan.hand or hand or nearer_hand(world, oid), reason=plan.reason)

    def motion(arm: Arm) -> None:
        with arm.free_space():  # the way in, to the via point: planned clear of the object
            # pushes with a fist (an open hand would straddle a narrow object)
            arm.grip(behavior in DIRECTIONS, seconds=0.2)
            arm.posture(plan.way.q_in)
            if plan.way.pre is not None:
                arm.follow(plan.way.pre, TRAVEL_SPEED / 2)
        if behavior in DIRECTIONS:
            _push(world, arm, oid, plan, result)
        elif plan.grasp:
            _grasp(world, arm, oid, plan, result)
        else:
            _touch(world, arm, oid, plan, result)

    return run_motion(world, oid, result, plan.hand, motion, on_sample)


# --- planning ---------------------------------------------------------------------------


def make_plan(world: World, oid: int, behavior: str, hand: str | None = None) -> _Plan:
    """The dry-run plan of ``behavior`` on object ``oid`` as it is now (the arm does not
    move): its ``hand`` is empty when no hand can act, ``reason`` says why."""
    if behavior in DIRECTIONS:
        return _plan_push(world, oid, np.array(DIRECTIONS[behavior]), hand)
    if behavior == "top-grasp":
        return _plan_top_grasp(world, oid, hand)
    if behavior == "side-grasp":
        return _plan_side_grasp(world, oid, hand)
    raise ValueError(f"behavior must be one of {BEHAVIORS}, got {behavior!r}")


def push_height(top: float) -> float:
    """The fist's height (m, robot frame) for an object whose top is at ``top``: half the
    object's height, with the pads clear of the table, and at most ``PUSH_TOP`` above it
    (where the arm still reaches far enough along the table)."""
    return TABLE_TOP + float(np.clip(0.5 * (top - TABLE_TOP), 0.026, PUSH_TOP))


def _plan_push(world: World, oid: int, d: np.ndarray, only: str | None) -> _Plan:
    pos, _ = world.pose(oid)
    _, hi = world.aabb(oid)
    half = half_extents(world, oid)
    along = half[1] if d[1] != 0 else half[0]
    clearance = along + PUSH_CLEARANCE
    at = np.array([pos[0] - d[0] * clearance, pos[1] - d[1] * clearance, push_height(hi[2])])
    longest = float(min(PUSH_DISTANCE, push_room(pos, half, d) + PUSH_CLEARANCE))
    shortest = PUSH_CLEARANCE + MIN_SHIFT
    if longest < shortest:
        return _Plan("", FINGERS_DOWN, reason="no room on the table to push it")
    if d[1] != 0:  # the hand on the side the push comes from first
        first = "l" if d[1] > 0 else "r"
    else:
        first = nearer_hand(world, oid)
    best = _Plan("", FINGERS_DOWN)
    best_key = (0.0, 0.0)
    failure = "approach point out of reach of both hands (or only through the object)"
    reach = world.reach
    direction = np.array([d[0], d[1], 0.0])
    box = object_box(world, oid)
    for side in _hands(first, only):
        way = way_in(world, side, oid, at, FINGERS_DOWN, False, FIST_MARGIN)
        if way is None:
            continue
        down = reach.line(side, way.q_via, at, FINGERS_DOWN)
        if not down.end.reached(PUSH_TURN) or not line_clear(world, side, down, box):
            continue
        failure = "push out of reach: no hand can move the object far enough"
        push = reach.line(side, down.end.q, at + (longest + RESERVE) * direction, FINGERS_DOWN)
        count = 0  # waypoints passed in a row
        while count < len(push.errors) and push.errors[count] < VIA_TOLERANCE:
            count += 1
        reached = [k for k in range(count) if push.errors[k] < POSITION_TOLERANCE]
        if not reached:
            continue
        gone = [float(np.dot(p - at, direction)) for p in push.points]
        limit = min(longest, gone[reached[-1]] - RESERVE) + 1e-9
        keep = [k for k in reached if gone[k] <= limit]
        if not keep or gone[keep[-1]] < shortest - 1e-9:
            continue
        line = push.upto(keep[-1] + 1)
        travel, strain = gone[keep[-1]], max(line.turns)
        key = (round(travel, 2), -round(strain, 2))
        if not best.hand or key > best_key:
            lines = {"down": down, "push": line}
            best = _Plan(side, FINGERS_DOWN, way, lines, True, travel)
            best_key = key
    if not best.hand:
        best.reason = failure
    elif best.travel < longest - 0.02:
        best.reason = f"push shortened to {best.travel:.2f} m by the arm's reach"
    elif longest < PUSH_DISTANCE:
        best.reason = f"push shortened to {best.travel:.2f} m by the table's edge"
    return best


def _grip_yaw(world: World, oid: int) -> float:
    """Tool yaw (rad) for a top grasp, the pads closing along the tool's y: across a box's
    narrow side, or across either side that fits the hand, whichever needs the hand turned
    least (a two-pad hand is the same turned half a turn); across a mug away from its
    handle; other round objects are the same from any side."""
    spec = world.get(oid).spec
    _, orn = world.pose(oid)
    yaw = yaw_of(orn)
    if spec.shape == "box":
        sides = [(spec.size[1], yaw), (spec.size[0], yaw - np.pi / 2)]  # (width, tool yaw)
        fits = [t for w, t in sides if w <= GRASP_WIDTH] or [min(sides)[1]]
        return min((_half_turn(t) for t in fits), key=abs)
    if spec.shape == "cup" and spec.handle:
        return _half_turn(yaw)
    return 0.0


def _half_turn(angle: float) -> float:
    return float((angle + np.pi / 2) % np.pi - np.pi / 2)


def _plan_grasp(world, oid, only, points, orn, width) -> _Plan:
    """The first hand (nearer first) whose dry run gets over (or before) the object, to it,
    and for a grasp up with it."""
    grasp = width <= GRASP_WIDTH
    entry = points.get("start", points["at"])
    reach = world.reach
    box = object_box(world, oid)
    for side in _hands(nearer_hand(world, oid), only):
        way = way_in(world, side, oid, entry, orn, "start" not in points, HAND_MARGIN)
        if way is None:
            continue
        lines = {"down": reach.line(side, way.q_via, entry, orn)}
        if not lines["down"].end.reached(GRASP_TURN) or not line_clear(
            world, side, lines["down"], box
        ):
            continue
        if "start" in points:
            lines["in"] = reach.line(side, lines["down"].end.q, points["at"], orn)
            if not lines["in"].end.reached(GRASP_TURN) or not line_clear(
                world, side, lines["in"], box
            ):
                continue
        if grasp:  # up LIFT, or as far as the arm reaches if that is at least LIFT_MIN
            last = lines.get("in", lines["down"]).end.q
            lift = reach.line(side, last, points["lift"], orn)
            count = 0
            while count < len(lift.errors) and lift.errors[count] < VIA_TOLERANCE:
                count += 1
            if count == 0 or lift.points[count - 1][2] - points["at"][2] < LIFT_MIN - 1e-9:
                continue
            lines["lift"] = lift.upto(count)
        reason = "" if grasp else f"too wide for the hand ({width:.3f} m): a touch only"
        return _Plan(side, orn, way, lines, grasp, reason=reason)
    return _Plan(
        "",
        orn,
        grasp=grasp,
        reason="grasp point out of reach of both hands (or only through the object)",
    )


def _plan_top_grasp(world: World, oid: int, only: str | None) -> _Plan:
    pos, _ = world.pose(oid)
    _, hi = world.aabb(oid)
    yaw = _grip_yaw(world, oid)
    orn = quat_from_euler((0.0, 0.0, yaw))
    width = width_across(world, oid, yaw + np.pi / 2)  # the pads close along the tool's y
    at = np.array([pos[0], pos[1], max(TABLE_TOP + 0.03, hi[2] - 0.03)])
    points = {"at": at, "lift": at + np.array([0.0, 0.0, LIFT])}
    return _plan_grasp(world, oid, only, points, orn, width)


def _plan_side_grasp(world: World, oid: int, only: str | None) -> _Plan:
    pos, _ = world.pose(oid)
    _, hi = world.aabb(oid)
    height = TABLE_TOP + float(np.clip(0.5 * (hi[2] - TABLE_TOP), 0.025, 0.06))
    depth = width_across(world, oid, 0.0) / 2
    start = np.array([pos[0] + depth + FINGER / 2 + 0.04, pos[1], height])
    centre = np.array([pos[0], pos[1], height])
    width = width_across(world, oid, np.pi / 2)  # from the front, the pads close along y
    points = {"start": start, "at": centre, "lift": centre + [0.0, 0.0, LIFT]}
    return _plan_grasp(world, oid, only, points, FINGERS_FORWARD, width)


# --- carrying out -----------------------------------------------------------------------


def _push(world: World, arm: Arm, oid: int, plan: _Plan, result: Result) -> None:
    """Down beside the object, the push, then back the way the hand came (an object that
    moved, moved away from it) and up to the parked posture. Lifting or sweeping from
    against the object could hook a rim or knock it over."""
    arm.follow(plan.lines["down"], FIST_DESCENT)
    result.reached = True
    arm.follow(plan.lines["push"], PUSH_SPEED)
    with arm.free_once(lambda: _let_go(world, arm, oid)):
        arm.follow(plan.lines["push"].back(), TRAVEL_SPEED / 2)
        arm.follow(plan.lines["down"].back(), TRAVEL_SPEED / 2)
    _home(world, arm, oid, plan, FIST_MARGIN)
    world.settle(1.0, tick=arm.tick)  # the time course goes on while the object comes to rest


def _grasp(world: World, arm: Arm, oid: int, plan: _Plan, result: Result) -> None:
    """To the object (stopping on touch), close, hold what the pads closed on, lift."""
    if "in" in plan.lines:  # side grasp: down in front of the object, then in to it
        arm.follow(plan.lines["down"], APPROACH_SPEED)
        arm.follow(plan.lines["in"], GRASP_SPEED, stop_on_touch=oid)
    else:
        arm.follow(plan.lines["down"], APPROACH_SPEED, stop_on_touch=oid)
    result.reached = True
    arm.grip(True, seconds=0.4)
    pads = arm.contact_force(oid)
    result.closed_on_object = "thumb" in pads and "fingers" in pads
    if result.closed_on_object:
        world.hold(oid, arm.tool)
    arm.follow(plan.lines["lift"], GRASP_SPEED)
    arm.hold(0.2)


def _touch(world: World, arm: Arm, oid: int, plan: _Plan, result: Result) -> None:
    """The grasp's approach on an object too wide for the hand: to the object, stopping on
    touching it, and back the way the hand came without closing."""
    if "in" in plan.lines:
        arm.follow(plan.lines["down"], APPROACH_SPEED)
        passed = arm.follow(plan.lines["in"], GRASP_SPEED, stop_on_touch=oid)
        with arm.free_once(lambda: _let_go(world, arm, oid)):
            arm.follow(plan.lines["in"].back(passed), GRASP_SPEED)
            arm.follow(plan.lines["down"].back(), TRAVEL_SPEED / 2)
    else:
        passed = arm.follow(plan.lines["down"], APPROACH_SPEED, stop_on_touch=oid)
        with arm.free_once(lambda: _let_go(world, arm, oid)):
            arm.follow(plan.lines["down"].back(passed), TRAVEL_SPEED / 2)
    result.reached = True
    _home(world, arm, oid, plan, HAND_MARGIN)


def _let_go(world: World, arm: Arm, oid: int) -> bool:
    """Whether the hand backing away may go on in free space: the object at rest and
    nothing of the robot touching it (the way back is the way in, away from it)."""
    if not world.resting():
        return False
    return not world.robot_touches(oid)


def _home(world: World, arm: Arm, oid: int, plan: _Plan, margin: float) -> None:
    """From the via point back the way the hand came in, to the parked posture: in free
    space when the object is at rest and the way back (up to where the way in began, then
    to the parked posture) keeps ``margin`` from where it is now."""
    park = world.reach.park(arm.side)
    legs = [(arm.q_cmd, park)]
    if plan.way.pre is not None:
        legs = [(arm.q_cmd, plan.way.pre.start_q), (plan.way.pre.start_q, park)]
    clear = world.resting() and all(
        sweep_clear(world, arm.side, a, b, oid, margin) for a, b in legs
    )
    with arm.free_space(clear):
        if plan.way.pre is not None:
            arm.follow(plan.way.pre.back(), TRAVEL_SPEED / 2)
        arm.park()
