"""The effect tutor: one of the thesis's 8 effect labels from ground truth before and after.

The labels are the thesis's (3.2): moved-left, moved-right, moved-forward, pulled, grasped,
knocked, disappeared, no-change; no-change is "the applied behavior could not generate any
notable change on the object" (footnote 1 of 3.4.1). The rules, checked in this order
(positions in the robot frame: x backward, y right):

1. disappeared: the object is off the table (outside its top, or below it): gone from the
   robot's view of the table (3.1.4, object presence).
2. grasped: a grasp ended with the object held by the hand and lifted at least GRASP_LIFT
   (the behaviors lift 12 cm: the margin is 9 cm).
3. knocked: the object's up axis turned more than KNOCK_TILT: it fell over (a fallen object
   turns about 90 degrees, one that rocks back stays within about 10). Balls are never
   knocked: any orientation of a ball is the same ball.
4. moved-left / moved-right / moved-forward / pulled: the centre moved at least MOVE_MIN
   across the table. MOVE_MIN is ten times perception's largest position error (3.4 mm,
   ``benchmarks/bench_perception_accuracy.py``) and several times what a touch of the hand
   nudges an object (under 1 cm), and half of what the smallest push that is started moves
   an object (8 cm, ``sim.behaviors.MIN_SHIFT``). The label is the axis the centre moved
   further along (left: -y, right: +y, forward: -x, pulled: +x); the behaviors push along
   the line through the object's centre, so a moved object's larger component is many
   times its smaller one, far from the diagonal where the two would tie.
5. no-change otherwise (out of reach, too large for the hand, or barely moved).

The thresholds were fixed from these physical margins before any accuracy was measured.
"""

from __future__ import annotations

import numpy as np

from sim.geometry import matrix_from_quat
from sim.world import TABLE_TOP, TABLE_X, TABLE_Y

MOVE_MIN = 0.04  # m
KNOCK_TILT = np.radians(40.0)
GRASP_LIFT = 0.03  # m


def up_axis_turn(before_orn, after_orn) -> float:
    """Angle (rad) between the object's up axis before and after."""
    up = [matrix_from_quat(o)[:, 2] for o in (before_orn, after_orn)]
    return float(np.arccos(np.clip(np.dot(up[0], up[1]), -1.0, 1.0)))


def off_table(pos) -> bool:
    x, y, z = pos
    inside = TABLE_X[0] <= x <= TABLE_X[1] and TABLE_Y[0] <= y <= TABLE_Y[1]
    return not inside or z < TABLE_TOP - 0.02


def label(
    before_pos, before_orn, after_pos, after_orn, *, is_ball: bool, grasp: bool, in_hand: bool
) -> str:
    """The effect label of one interaction (see the module docstring for the rules)."""
    before_pos, after_pos = np.asarray(before_pos), np.asarray(after_pos)
    if off_table(after_pos):
        return "disappeared"
    if grasp and in_hand and after_pos[2] - before_pos[2] >= GRASP_LIFT:
        return "grasped"
    if not is_ball and up_axis_turn(before_orn, after_orn) > KNOCK_TILT:
        return "knocked"
    dx, dy = (after_pos - before_pos)[:2]
    if np.hypot(dx, dy) < MOVE_MIN:
        return "no-change"
    if abs(dy) >= abs(dx):
        return "moved-left" if dy < 0 else "moved-right"
    return "moved-forward" if dx < 0 else "pulled"
