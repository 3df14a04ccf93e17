"""Pushing with a held object (thesis 5.1: "Push the edgy box with the thin cylinder").

A tool is a catalogue object the closed hand can hold by one end: a box or a cylinder
whose cross-section fits the hand (``behaviors.GRASP_WIDTH``) and which is at least twice
as long as it is thick. As in iCub tool-use experiments, where a person hands the robot
its tool, the tool is put into the hand (``take``): held ``GRIP`` m from one end in a
fist, level, pointing forward (away from the body, ``POINTING``). The fist keeps the
fingers-down orientation of the hand's pushes, so the plan knows where the stick is. The
hold is the grasp's (a fixed joint, ``World.hold``); the tool does not collide with the
robot that holds it.

A tool push (``TOOL_BEHAVIORS``) moves the stick, not the fist, against the object, 20 cm
along the push's direction (thesis 3.1.2), shortened by the arm's reach or the table's
edge as the hand's pushes are:

- **along the stick** (push-forward): the stick's end comes down ``END_CLEARANCE`` m
  before the object and pokes it away, the fist the tool's length nearer the body;
- **across the stick** (push-left, push-right): the stick comes down ``SIDE_CLEARANCE`` m
  beside the object with the object's centre line crossing it, the fist nearer the body
  (from the stick's end just past the object's far side to ``FIST_CLEARANCE`` m before
  its near side, the longest the arm reaches); a tool too short to cross the centre line
  from there is not used ("too short"). The hand on the side the push comes from first.

A straight stick cannot pull (it has no hook): ``tool-pull`` is a hook's (``sim.hook``),
which does not push. The fist comes in from the parked arm to above where the stick comes
down (as high as ``OVER`` over the object, or lower where the arm does not reach that high)
by a posture move checked to keep the stick, the fist and the arm clear of the object, then
straight down: the stick lies beside the object (or before it) all the way down. After the
push the arm parks and the tool is put back where it was taken from (``put_back``), as a
person taking it back would. Nothing here reads a label; the effect is the physics'. This
module is not part of the shipped placements' fingerprint: the hand's six behaviors are
unchanged by it.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from core.tool_relations import (  # the hold's geometry, shared with the learner's relations
    CENTRE_PAST,
    DIRECTIONS,
    END_CLEARANCE,
    FIST_CLEARANCE,
    GRIP,
    PULL,
    PUSHES,
    SIDE_CLEARANCE,
    SLENDER,
)
from sim.arm import FINGERS_DOWN, Arm
from sim.behaviors import (
    FIST_DESCENT,
    FIST_MARGIN,
    GRASP_WIDTH,
    MIN_SHIFT,
    PUSH_DISTANCE,
    PUSH_SPEED,
    PUSH_TOP,
    RESERVE,
    TRAVEL_SPEED,
)
from sim.clearance import arm_clear, half_extents, nearer_hand, object_box, push_room
from sim.episode import Result, let_go_first, run_motion
from sim.geometry import compose, invert, matrix_from_quat, yaw_of
from sim.objects import ObjectSpec
from sim.reach import POSITION_TOLERANCE, Line
from sim.world import TABLE_TOP, World

#: behavior -> the push's direction (robot frame: x backward, y right), as the hand's
TOOL_DIRECTIONS = DIRECTIONS
TOOL_BEHAVIORS = tuple(TOOL_DIRECTIONS)
OVER = 0.08  # m above the object's top (and the stick's) the fist comes down from, at most
OVER_MIN = 0.04  # m above the stick's height: as low as the fist comes down from
STICK_MARGIN = 0.01  # m the stick keeps from the object on the way in
TOOL_TURN = 0.15  # rad: the orientation error the fist may have (the stick turns with it)


class NotATool(ValueError):
    """The object cannot be held as a tool (the message says why)."""


def tool_shape(spec: ObjectSpec) -> tuple[int, float, float]:
    """(index of the long axis in the body frame, length, thickness) of a would-be tool,
    all in m; raises NotATool for an object the hand cannot hold by one end."""
    if spec.shape == "hook":  # held by its shaft: length along x, a square section
        return 0, float(spec.size[0]), float(spec.size[2])
    if spec.shape == "box":
        sizes = list(spec.size)
    elif spec.shape == "cylinder":
        sizes = [2 * spec.radius, 2 * spec.radius, spec.height]
    else:
        raise NotATool(
            f"{spec.name} ({spec.shape}) is not a tool: only boxes, cylinders and hooks are"
        )
    axis = int(np.argmax(sizes))
    length = float(sizes[axis])
    thickness = float(max(s for k, s in enumerate(sizes) if k != axis))
    if thickness > GRASP_WIDTH:
        raise NotATool(f"{spec.name} is {thickness:.3f} m thick: too thick for the hand to hold")
    if length < SLENDER * thickness:
        raise NotATool(f"{spec.name} is {length:.3f} m long: too short to push with")
    return axis, length, thickness


def is_hook(spec: ObjectSpec) -> bool:  # a tool to pull with (sim.hook)
    return spec.shape == "hook"


def is_tool(spec: ObjectSpec) -> bool:
    """Whether the hand can hold the object to push with (a hook pulls: ``is_hook``)."""
    if is_hook(spec):
        return False
    try:
        tool_shape(spec)
    except NotATool:
        return False
    return True


#: The direction (robot frame) a held tool points: forward, away from the body.
POINTING = np.array([-1.0, 0.0, 0.0])


def _rotation_between(a: np.ndarray, b: np.ndarray) -> tuple:
    """A quaternion turning unit vector ``a`` onto unit vector ``b`` (opposite ones too)."""
    if float(np.dot(a, b)) < -1 + 1e-9:  # opposite: half a turn about an axis across them
        across = np.cross(a, [0.0, 0.0, 1.0])
        if np.linalg.norm(across) < 1e-9:
            across = np.cross(a, [1.0, 0.0, 0.0])
        return tuple([*(across / np.linalg.norm(across)).tolist(), 0.0])
    axis = np.cross(a, b)
    q = np.array([*axis, 1.0 + float(np.dot(a, b))])
    return tuple((q / np.linalg.norm(q)).tolist())


@dataclasses.dataclass
class Held:
    """A tool in hand: which, which hand, reach past the fist (m), thickness, where it lay."""

    oid: int
    side: str
    reach: float
    thickness: float
    taken_from: tuple[float, float, float]


def take(world: World, tool: int, side: str, on_sample=None, bar: int = 0) -> Held:
    """Put object ``tool`` into the (parked) hand ``side``, held by one end (module
    docstring); a hook (``sim.hook``) by its shaft's end, its bar level and pointing to the
    robot's right (``bar`` +1) or left (-1). Raises NotATool for an object that is not one."""
    spec = world.get(tool).spec
    axis, length, thickness = tool_shape(spec)
    pos, orn = world.pose(tool)
    taken = (float(pos[0]), float(pos[1]), yaw_of(orn))
    arm = Arm(world, side, on_sample)
    hand_pos, hand_orn = arm.tool_pose()
    u = POINTING
    centre = u * (length / 2 - GRIP)
    if spec.shape == "hook":  # body x along u, body y (the bar's way) to the robot's `bar`
        if bar not in (1, -1):
            raise ValueError(f"a hook's bar points right (1) or left (-1), got {bar}")
        body_orn = (0.0, 1.0, 0.0, 0.0) if bar > 0 else (0.0, 0.0, 1.0, 0.0)
        centre = centre + np.array([0.0, bar * (spec.size[1] - thickness) / 2, 0.0])
    else:
        body_orn = _rotation_between(np.eye(3)[axis], u)
    # the tool's pose with the hand fingers down, then carried into the hand's actual pose
    rel_pos, rel_orn = compose(*invert((0, 0, 0), FINGERS_DOWN), centre, body_orn)
    world_pos, world_orn = compose(hand_pos, hand_orn, rel_pos, rel_orn)
    world.set_pose(tool, world_pos, world_orn)
    world.collide_with_robot(tool, False)
    world.hold(tool, arm.tool)
    arm.grip(True, seconds=0.2)
    return Held(tool, side, length - GRIP, thickness, taken)


def put_back(world: World, held: Held) -> None:
    """Let go of the tool and stand it back where it was taken from."""
    world.release()
    world.collide_with_robot(held.oid, True)
    world.place(held.oid, *held.taken_from)


@dataclasses.dataclass
class ToolPlan:
    """The dry-run plan of a tool push: the hand; ``q_pre``, the joint angles over where the
    stick comes down (a posture move from the parked arm gets there); the lines ``down``
    and ``push``; the contact's distance along the stick from the fist; the push's travel.
    ``hand`` is empty when no hand can do it, ``reason`` says why."""

    hand: str
    q_pre: np.ndarray | None = None
    lines: dict[str, Line] = dataclasses.field(default_factory=dict)
    contact: float = 0.0
    travel: float = 0.0
    reason: str = ""
    bar: int = 0  # a hook's: the side its bar points to (1 right, -1 left)


def stick_height(top: float, thickness: float) -> float:
    """The stick's axis height (m, robot frame) for an object whose top is at ``top``:
    half the object's height, the stick and the fist clear of the table, at most
    ``PUSH_TOP`` above it."""
    low = max(0.026, thickness / 2 + 0.008)
    return TABLE_TOP + float(np.clip(0.5 * (top - TABLE_TOP), low, max(low, PUSH_TOP)))


def _contacts(reach: float, depth: float) -> list[float]:
    """Distances (m) along the stick from the fist to where the object's centre line
    crosses it, for a sweep across the stick, longest first: from the stick's end just
    past the object's far side down to the fist ``FIST_CLEARANCE`` beside its near side;
    empty when the tool cannot reach past the centre line from there."""
    lo, hi = depth + FIST_CLEARANCE, reach - CENTRE_PAST
    if hi < lo:
        return []
    return sorted(
        {round(c, 4) for c in np.linspace(min(hi, reach - depth - 0.01), lo, 4) if c >= lo},
        reverse=True,
    )


def _over(world, side: str, at, z: float, oid: int, reach: float, thick: float, bar: float = 0.0):
    """The dry run's solution for the fist over ``at``, where the stick comes down from
    (straight down: the stick lies beside the object, or before it, all the way): from
    ``OVER`` above the object's top down to ``OVER_MIN`` above the stick's height, the
    first the hand passes whose posture move from the parked arm keeps the stick (and a
    hook's ``bar``), the fist and the arm clear of the object (``_sweep_clear``); None when
    none is."""
    top = world.aabb(oid)[1][2]
    park = world.reach.park(side)
    box = object_box(world, oid)
    for height in np.arange(max(top, z) + thick / 2 + OVER, z + OVER_MIN - 1e-9, -0.02):
        solution = world.reach.solve(side, (at[0], at[1], height), FINGERS_DOWN)
        if solution.passes() and _sweep_clear(
            world, side, park, solution.q, box, reach, thick, bar
        ):
            return solution
    return None


def _sweep_clear(world, side: str, q_from, q_to, box, reach: float, thick: float, bar=0.0) -> bool:
    """Whether a posture move from ``q_from`` to ``q_to`` keeps the held stick (its axis
    from the fist's end to its tip; a hook's bar from there ``bar`` m to the tool's right,
    negative: left), the fist and the arm clear of the object's ``box``, checked at twelve
    points of the move."""
    lo, hi = box
    hi = hi + np.array([0.0, 0.0, 0.01])
    for f in np.linspace(0.0, 1.0, 13)[1:]:
        q = q_from + f * (q_to - q_from)
        if not arm_clear(world, side, q, box):
            return False
        fist, orn = world.reach.tool(side, q)
        turn = matrix_from_quat(orn)
        along = turn @ POINTING
        points = fist + np.outer(np.linspace(-GRIP, reach, 8), along)
        if bar:
            lateral = turn @ np.array([0.0, 1.0, 0.0])
            points = np.vstack(
                [points, fist + reach * along + np.outer(np.linspace(0, bar, 6), lateral)]
            )
        gaps = np.linalg.norm(points - np.clip(points, lo, hi), axis=1)
        if gaps.min() < thick / 2 + STICK_MARGIN:
            return False
        if np.linalg.norm(fist - np.clip(fist, lo, hi)) < FIST_MARGIN:
            return False
    return True


def plan_tool(world: World, oid: int, behavior: str, reach: float, thickness: float) -> ToolPlan:
    """The plan of ``behavior`` on object ``oid`` with a held tool of ``reach`` (m from the
    fist to its end) and ``thickness`` (module docstring): the first hand and contact along
    the stick whose dry run gets the stick down beside the object and pushes it at least
    ``MIN_SHIFT``."""
    if behavior not in PUSHES:
        raise ValueError(
            f"behavior must be one of {list(PUSHES)} (sim.hook plans a pull), got {behavior!r}"
        )
    d2 = np.array(TOOL_DIRECTIONS[behavior])
    d = np.array([d2[0], d2[1], 0.0])
    u = POINTING
    pos, _ = world.pose(oid)
    _, hi = world.aabb(oid)
    half = half_extents(world, oid)
    z = stick_height(hi[2], thickness)
    centre = np.array([pos[0], pos[1], z])
    if d2[0] != 0:  # along the stick: poke with its end
        tips = [(centre - d * (half[0] + END_CLEARANCE), reach)]
        gap = END_CLEARANCE
        first = nearer_hand(world, oid)
    else:  # across it: the stick comes down beside the object, the fist nearer the robot
        contacts = _contacts(reach, half[0])
        if not contacts:
            return ToolPlan(
                "",
                reason=f"the tool is too short: it reaches {reach:.2f} m, "
                f"{half[0] + FIST_CLEARANCE + CENTRE_PAST:.2f} m needed",
            )
        beside = centre - d * (half[1] + SIDE_CLEARANCE + thickness / 2)
        tips = [(beside, c) for c in contacts]
        gap = SIDE_CLEARANCE
        first = "l" if d2[1] > 0 else "r"  # the hand on the side the push comes from
    longest = float(min(PUSH_DISTANCE, push_room(pos, half, d2) + gap))
    if longest < gap + MIN_SHIFT:
        return ToolPlan("", reason="no room on the table to push it")
    failure = "the tool's approach is out of reach of both hands"
    for side in (first, "l" if first == "r" else "r"):
        for point, contact in tips:
            at = point - u * contact  # the fist's tool point
            pre = _over(world, side, at, z, oid, reach, thickness)
            if pre is None:
                continue
            down = world.reach.line(side, pre.q, at, FINGERS_DOWN)
            if not down.end.reached(TOOL_TURN):
                continue
            failure = "push out of reach: no hand can move the tool far enough"
            made = stroke(world, side, down.end.q, at, d, longest, gap)
            if made is None:
                continue
            line, travel = made
            plan = ToolPlan(side, pre.q, {"down": down, "push": line}, contact, travel)
            plan.reason = shortened("push", travel, longest)
            return plan
    return ToolPlan("", reason=failure)


def stroke(world: World, side: str, q, at: np.ndarray, d: np.ndarray, longest: float, gap: float):
    """(the line, its travel in m) of a push or pull of the fist at ``at`` (joints ``q``)
    along ``d``: the waypoints the arm follows within the tolerances, at most ``longest``
    and keeping ``RESERVE`` of the reach; None when that is under ``gap + MIN_SHIFT``."""
    line = world.reach.line(side, q, at + (longest + RESERVE) * d, FINGERS_DOWN)
    gone = [float(np.dot(p - at, d)) for p in line.points]
    good = 0
    while (
        good < len(line.errors)
        and line.errors[good] < POSITION_TOLERANCE
        and line.turns[good] < TOOL_TURN
    ):
        good += 1
    if not good:
        return None
    limit = min(longest, gone[good - 1] - RESERVE) + 1e-9
    keep = [k for k in range(good) if gone[k] <= limit]
    if not keep or gone[keep[-1]] < gap + MIN_SHIFT - 1e-9:
        return None
    return line.upto(keep[-1] + 1), gone[keep[-1]]


def shortened(verb: str, travel: float, longest: float) -> str:
    """Why a push (or pull) of ``travel`` m is shorter than the thesis's 20 cm ("" if not)."""
    if travel < longest - 0.02:
        return f"{verb} shortened to {travel:.2f} m by the arm's reach"
    if longest < PUSH_DISTANCE:
        return f"{verb} shortened to {travel:.2f} m by the table's edge"
    return ""


def act_with(world: World, oid: int, tool: int, behavior: str, on_sample=None) -> Result:
    """Push object ``oid`` with object ``tool`` (``behavior`` one of TOOL_BEHAVIORS; a pull
    with a hook, ``sim.hook``): the tool is put into the hand that can do it, the push is
    made, the arm parks and the tool is put back. Raises NotATool (before anything moves)
    for an object that is not one, or not one for this behavior (a straight tool cannot
    pull, a hook does not push), ValueError for the tool and the object being the same."""
    if behavior not in TOOL_DIRECTIONS:
        raise ValueError(f"behavior must be one of {TOOL_BEHAVIORS}, got {behavior!r}")
    if tool == oid:
        raise ValueError("the tool and the object pushed must be two objects")
    spec = world.get(tool).spec
    if behavior == PULL:
        if not is_hook(spec):
            tool_shape(spec)  # an object that is no tool at all says so first
            raise NotATool(f"{spec.name} cannot pull: a straight tool has no hook")
        from sim.hook import plan_pull  # sim.hook builds on this module

        let_go_first(world)
        plan = plan_pull(world, oid, spec)
    else:
        if is_hook(spec):
            raise NotATool(f"{spec.name} is a hook: it pulls (tool-pull), it does not push")
        _, length, thickness = tool_shape(spec)
        let_go_first(world)
        plan = plan_tool(world, oid, behavior, length - GRIP, thickness)
    result = Result(behavior, oid, plan.hand or nearer_hand(world, oid), reason=plan.reason)

    def motion(arm: Arm) -> None:
        held = take(world, tool, plan.hand, arm.on_sample, plan.bar)
        arm.posture(plan.q_pre)
        arm.follow(plan.lines["down"], FIST_DESCENT)
        result.reached = True
        arm.follow(plan.lines["push"], PUSH_SPEED)
        arm.follow(plan.lines["push"].back(), TRAVEL_SPEED / 2)
        arm.follow(plan.lines["down"].back(), TRAVEL_SPEED / 2)
        arm.park()
        put_back(world, held)
        world.settle(1.0, tick=arm.tick)

    def tool_touches() -> bool:  # the stick's contact with the object: no sensor of the arm's
        return world.objects_touch(oid, tool)

    return run_motion(world, oid, result, plan.hand, motion, on_sample, sensed=tool_touches)
