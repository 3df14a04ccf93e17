"""Where an object is and what may come near it, for the behaviors' dry runs (the hand's,
``sim.behaviors``, and the tool's, ``sim.tool``): the object's footprint and box, the room
the table leaves to push it, the hand nearer it, and whether an arm's posture, a planned
line or a posture move keeps clear of it; the way the hand comes in (``way_in``). Part of
the shipped placements' fingerprint."""

from __future__ import annotations

import dataclasses

import numpy as np

from sim.geometry import matrix_from_quat, yaw_of
from sim.objects import footprint_extents
from sim.reach import Line
from sim.robot_model import FINGER
from sim.world import TABLE_TOP, TABLE_X, TABLE_Y, World

PULL_MARGIN = 0.08  # m: a pulled object stops this far from the table's near edge
EDGE_MARGIN = 0.10  # m: a pushed object stops this far from the table's other edges
WRIST_MARGIN = 0.04  # m a posture move keeps the wrist from an object
ARM_MARGIN = 0.01  # m the upper arm and forearm keep from an object (only the hand touches)
SWEEP_END = 0.04  # m: how near the move's end the check stops (the end is planned)
VIA_OVER = 0.055  # m above an object's top where the hand travels over it
VIA_HEIGHT = 0.10  # m above the table, at least, where the hand comes over an object
VIA_BESIDE = 0.04  # m above a push's approach point where the fist comes down from
PRE_HEIGHT = 0.16  # m (robot frame, 21 cm above the table): the highest a way in starts


def nearer_hand(world: World, oid: int) -> str:
    """'r' for an object on the robot's right (y >= 0), else 'l'."""
    return "r" if world.pose(oid)[0][1] >= 0 else "l"


def push_room(pos, half, d) -> float:
    """How far (m) the object can go along ``d`` and stay clear of the table's edge."""
    if d[0] > 0:
        return (TABLE_X[1] - PULL_MARGIN) - (pos[0] + half[0])
    if d[0] < 0:
        return (pos[0] - half[0]) - (TABLE_X[0] + EDGE_MARGIN)
    if d[1] > 0:
        return (TABLE_Y[1] - EDGE_MARGIN) - (pos[1] + half[1])
    return (pos[1] - half[1]) - (TABLE_Y[0] + EDGE_MARGIN)


def half_extents(world: World, oid: int) -> np.ndarray:
    """Half the object's footprint along x and along y (m; its larger reach each way)."""
    return np.array([width_across(world, oid, 0.0), width_across(world, oid, np.pi / 2)]) / 2


def footprint_box(world: World, oid: int) -> tuple[np.ndarray, np.ndarray]:
    """The axis-aligned rectangle (x, y; m) around the object's footprint."""
    pos, _ = world.pose(oid)
    half = half_extents(world, oid)
    return pos[:2] - half, pos[:2] + half


def width_across(world: World, oid: int, angle: float) -> float:
    """The object's footprint width (m) along ``angle``, or for a grasp's check twice its
    larger reach from the centre (the hand centres on the object, so a mug's handle must
    fit inside one open pad)."""
    return 2 * max(extents(world, oid, angle))


def extents(world: World, oid: int, angle: float) -> tuple[float, float]:
    spec = world.get(oid).spec
    _, orn = world.pose(oid)
    yaw = yaw_of(orn)
    return footprint_extents(spec, yaw, angle, world.aabb(oid))


def object_box(world: World, oid: int) -> tuple[np.ndarray, np.ndarray]:
    """The object's box (m): its footprint rectangle, from the table to its top."""
    lo_xy, hi_xy = footprint_box(world, oid)
    top = world.aabb(oid)[1][2]
    return np.array([*lo_xy, TABLE_TOP]), np.array([*hi_xy, top])


def arm_clear(world: World, side: str, q, box) -> bool:
    """Whether the upper arm and forearm at ``q`` keep ``ARM_MARGIN`` (plus their radius)
    from the object's box: only the hand may touch the object."""
    lo, hi = box
    points = world.reach.arm_points(side, q)
    gaps = np.linalg.norm(points - np.clip(points, lo, hi), axis=1)
    return bool(np.all(gaps > 0.028 + ARM_MARGIN))


def line_clear(world: World, side: str, line: Line, box) -> bool:
    return all(arm_clear(world, side, q, box) for q in line.qs)


def sweep_clear(world: World, side: str, q_from, q_to, oid: int, margin: float) -> bool:
    """Whether a posture move from ``q_from`` to ``q_to`` keeps the hand and wrist
    ``margin`` m clear of the object (its footprint, up to its top and a little over), and
    the arm clear of it (``arm_clear``), checked at twelve points of the move; the move's
    end, which the plan puts beside or over the object, is exempt for the hand within
    ``SWEEP_END`` of it."""
    lo, hi = footprint_box(world, oid)
    box = object_box(world, oid)
    top = box[1][2] + 0.03
    end, _ = world.reach.tool(side, q_to)
    for f in np.linspace(0.0, 1.0, 13)[1:]:
        q = q_from + f * (q_to - q_from)
        if not arm_clear(world, side, q, box):
            return False
        tool, orn = world.reach.tool(side, q)
        wrist = tool + matrix_from_quat(orn)[:, 2] * 0.0725
        for point, room in ((tool, margin), (wrist, WRIST_MARGIN)):
            if np.linalg.norm(point - end) < SWEEP_END:
                continue
            gap = np.linalg.norm(point[:2] - np.clip(point[:2], lo, hi))
            if gap < room and point[2] < top:
                return False
    return True


@dataclasses.dataclass
class Way:
    """How the hand comes in from its parked posture: a posture move to ``q_in``, then, when
    ``pre`` is set, the line ``pre`` down to the via point; ``via``/``q_via``: the point over
    (or beside) the object the hand comes down from, and the joint angles there."""

    via: np.ndarray
    q_via: np.ndarray
    q_in: np.ndarray
    pre: Line | None = None


def way_in(world: World, side: str, oid: int, point, orn, over: bool, margin: float) -> Way | None:
    """How the hand gets over (or beside) ``point`` to come down to it; None when it cannot.
    Over the object (``over=True``: a top grasp) the hand comes down from ``VIA_OVER`` above
    its top (at least ``VIA_HEIGHT`` above the table), else from as high as it reaches with
    the pads still clear of the top. Beside it (``over=False``) it comes down from
    ``VIA_BESIDE`` above the point, or higher if it must. The posture move from the parked
    arm goes straight there when it keeps clear of the object (``sweep_clear``), else to a
    point higher above the via, and down from there. ``margin``: how far (m) the hand's
    tool point keeps from the object on the way (the fist is narrower than the open hand)."""
    _, hi = world.aabb(oid)
    want = max(hi[2] + VIA_OVER, TABLE_TOP + VIA_HEIGHT)
    if over:
        heights = np.arange(want, hi[2] + FINGER / 2 + 0.01 - 1e-9, -0.02)
    else:
        heights = np.arange(point[2] + VIA_BESIDE, want + 1e-9, 0.02)
    park = world.reach.park(side)
    for z in heights:
        via = np.array([point[0], point[1], z])
        solution = world.reach.solve(side, via, orn)
        if not solution.passes():
            continue
        if sweep_clear(world, side, park, solution.q, oid, margin):
            return Way(via, solution.q, solution.q)
        for z_pre in np.arange(PRE_HEIGHT, z + 0.04 - 1e-9, -0.02):
            pre = world.reach.solve(side, (point[0], point[1], z_pre), orn)
            if pre.passes() and sweep_clear(world, side, park, pre.q, oid, margin):
                down = world.reach.line(side, pre.q, via, orn)
                if down.end.passes():
                    return Way(via, down.end.q, pre.q, down)
    return None
