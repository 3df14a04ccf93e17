"""Whether a hand can be sent to a point safely, decided before anything moves.

The simulator's ``reach`` (the calibration's poses, or a user's) raises the hand to the
ready point and goes from there in a straight line to the target. ``reach_problem`` says
why not (``conflict``, naming the object) when the hand's tool point, on its straight way
from where it is to the ready point and on to the target, would come within ``HAND_ROOM``
of an object's box (footprint, table to top), or the arm, in the postures the kinematic copy
(``world.reach``) plans for that way, within ``ARM_ROOM``. An object held in the hand moves
with it and is not in the way. A target beyond the hand's reach is not refused: the hand
goes as near as it gets, and the reply's ``reached`` and ``error`` say how near. Kept
apart from ``sim/behaviors.py``, whose code is in the shipped placements' fingerprint.
"""

from __future__ import annotations

import numpy as np

from sim.arm import FINGERS_DOWN, READY_TOOL
from sim.world import TABLE_TOP, World

HAND_ROOM = 0.05  # m around the tool point that the hand fills (its pads, fingers down)
ARM_ROOM = 0.028 + 0.01  # m: the upper arm's radius and the margin the behaviors keep
STEP = 0.01  # m between the points checked on the hand's way to the ready point


def ready_point(side: str) -> np.ndarray:
    x, y, z = READY_TOOL
    return np.array([x, y if side == "r" else -y, z])


def _gap(points: np.ndarray, box: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    lo, hi = box
    return np.linalg.norm(points - np.clip(points, lo, hi), axis=1)


def _segment(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    legs = max(1, int(np.ceil(np.linalg.norm(b - a) / STEP)))
    return a + np.linspace(0.0, 1.0, legs + 1)[:, None] * (b - a)


def reach_problem(world: World, side: str, target, here=None) -> tuple[str, str] | None:
    """(code, sentence) when sending the ``side`` hand to ``target`` (m, robot frame) would
    go through an object, None when the way is clear. ``here``: the tool point now
    (default: the ready point)."""
    hand = {"r": "right", "l": "left"}[side]
    target = np.asarray(target, dtype=float)
    ready = ready_point(side)
    here = ready if here is None else np.asarray(here, dtype=float)
    hand_points = np.vstack([_segment(here, ready), _segment(ready, target)])
    start = world.reach.solve(side, ready, FINGERS_DOWN)
    line = world.reach.line(side, start.q, target, FINGERS_DOWN)  # the arm's way, as planned
    arm_points = np.vstack([world.reach.arm_points(side, q) for q in [start.q, *line.qs]])
    held = world.held
    for oid in sorted(world.bodies):
        if oid == held:
            continue
        lo, hi = world.aabb(oid)
        box = (np.array([lo[0], lo[1], TABLE_TOP]), np.asarray(hi, dtype=float))
        if _gap(hand_points, box).min() < HAND_ROOM or _gap(arm_points, box).min() < ARM_ROOM:
            return "conflict", (
                f"the {hand} hand's way to ({target[0]:.3f}, {target[1]:.3f}, {target[2]:.3f}) "
                f"passes through object {oid} ({world.get(oid).spec.name}) at "
                f"({(lo[0] + hi[0]) / 2:.2f}, {(lo[1] + hi[1]) / 2:.2f}); take it off (`remove`) "
                "or `reset` the world, or reach elsewhere; nothing was moved"
            )
    return None
