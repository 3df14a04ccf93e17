"""The arm's kinematics on a copy of the robot: dry runs that plan the joints' path.

A behavior plans its motion before the arm moves: every point of it is solved here, by the
damped least-squares inverse kinematics of the torso + arm chain (Wampler 1986; Buss 2004,
"Introduction to inverse kinematics with Jacobian transpose, pseudoinverse and damped least
squares methods"; a null-space term pulls toward the READY posture, joint limits clip) on a
kinematic copy of the robot (the engine's ``sim.engine.Kinematics``: forward kinematics and
the tool's Jacobian), with no physics and no objects. The damped least squares are on the
engine's analytic Jacobian (pybullet's ``calculateJacobian``, MuJoCo's ``mj_jacBody``), not
a library's IK: the same nine-joint chain, the same steps on either engine, and the two
copies agree to 1e-9 (``tests/unit/test_reach_tutor.py``), so the plans, and the shipped
placements made from them, are the same on both. A straight line of the hand becomes a list
of joint angles, one every ``STEP`` m along it (``ReachModel.line``); the arm then follows
exactly those angles (``Arm.follow``) and the physics only adds the motors' lag and the
load. A point the dry run does not reach is one the arm does not go to: a behavior whose
path no hand reaches leaves the arm still (thesis 3.2, footnote 1 of 3.4.1: what the robot
cannot reach does not change). The copy never touches the world, so the world's physics is
the same with or without it, and the same question always gets the same answer.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from sim.geometry import rotation_error
from sim.robot_model import arm_links

if TYPE_CHECKING:
    from sim.engine import Kinematics

DAMPING = 0.05
ROT_WEIGHT = 0.3  # metres per radian when mixing position and orientation errors
POSTURE_GAIN = 0.05
#: The posture the null-space term pulls toward, and where every dry run of a new
#: behavior starts (torso 2 + arm 7 joints, rad): elbow bent, hand over the near table,
#: fingers down.
READY = np.array([0.0, 0.0, 0.9, 0.0, 0.0, 0.5, 0.0, -1.4, 0.0])
#: Where the arm waits between behaviors (torso 2 + arm 7 joints, rad; right arm, the left
#: rolls the other way): the upper arm raised forward and out, the elbow bent, the hand
#: about 0.3 m above the table beside the body, higher than anything perception takes for
#: an object (its clusters reaching over 0.26 m are a hand or an arm).
PARK = np.array([0.0, 0.0, 1.2, 0.8, 0.0, 1.6, 0.0, -1.39, 0.0])

POSITION_TOLERANCE = 0.01  # m: a point of contact the tool gets this close to is reached
VIA_TOLERANCE = 0.02  # m: the same for a point the hand only passes (over the object)
VIA_TURN = 0.5  # rad: the orientation error allowed there
ITERATIONS = 150  # DLS steps at most on a target (a reachable point converges in 10-40)
STEP = 0.02  # m between the waypoints of a line
WAYPOINT_ITERATIONS = 6  # DLS steps per waypoint on the way
STALL, STALL_GAIN = 12, 0.0005  # a dry run that gains under 0.5 mm in 12 steps has stalled
_DAMPED = DAMPING**2 * np.eye(6)  # the damping term of every step (made once)
_IDENTITY = np.eye(len(READY))


@dataclasses.dataclass(frozen=True)
class Solution:
    """The end of one dry run: joint angles (rad, torso + arm), where the tool got (m),
    its position error (m) and orientation error (rad)."""

    q: np.ndarray
    tool: np.ndarray
    position_error: float
    rotation_error: float

    def reached(self, rotation_tolerance: float, tolerance: float = POSITION_TOLERANCE) -> bool:
        return self.position_error < tolerance and self.rotation_error < rotation_tolerance

    def passes(self) -> bool:
        """Close enough for a via point (the hand passes it on the way)."""
        return self.reached(VIA_TURN, VIA_TOLERANCE)


@dataclasses.dataclass(frozen=True)
class Line:
    """A planned straight move of the hand: the joint angles at each waypoint (rad), where
    the tool is there (m), and how the last one ended."""

    qs: list[np.ndarray]
    points: list[np.ndarray]
    errors: list[float]  # m, the tool's distance from each waypoint
    turns: list[float]  # rad, the tool's orientation error at each waypoint
    end: Solution
    start_q: np.ndarray
    start: np.ndarray

    def back(self, passed: int | None = None) -> Line:
        """The way back to the line's start from its waypoint ``passed`` (default: the
        end), through the same angles."""
        passed = len(self.qs) if passed is None else passed
        qs = self.qs[: max(0, passed - 1)][::-1] + [self.start_q]
        points = self.points[: max(0, passed - 1)][::-1] + [self.start]
        zeros = [0.0] * len(qs)
        here = passed - 1
        return Line(qs, points, zeros, zeros, self.end, self.qs[here] if passed else self.start_q,
                    self.points[here] if passed else self.start)  # fmt: skip

    def upto(self, count: int) -> Line:
        """The first ``count`` waypoints."""
        return dataclasses.replace(
            self,
            qs=self.qs[:count],
            points=self.points[:count],
            errors=self.errors[:count],
            turns=self.turns[:count],
            end=Solution(
                self.qs[count - 1],
                self.points[count - 1],
                self.errors[count - 1],
                self.turns[count - 1],
            ),
        )


class ReachModel:
    """A kinematic copy of the robot for IK dry runs, on the engine's ``Kinematics``. Not
    thread-safe (one per world)."""

    def __init__(self, kinematics: Kinematics) -> None:
        self.kinematics = kinematics
        self.limits = {side: kinematics.limits(side) for side in ("r", "l")}

    # --- kinematics ---------------------------------------------------------------------

    def tool(self, side: str, q: np.ndarray) -> tuple[np.ndarray, tuple]:
        """Forward kinematics: the tool's position (m) and orientation (x, y, z, w) at the
        chain's angles ``q`` (rad)."""
        return self.kinematics.tool(side, q)

    def arm_points(self, side: str, q: np.ndarray) -> np.ndarray:
        """Points along the upper arm and the forearm (m) at the angles ``q``: five on each,
        shoulder to elbow and elbow to three quarters of the way to the wrist (the rest is
        next to the hand, which may touch what it acts on); upper arm radius 0.028 m,
        forearm 0.024."""
        shoulder, elbow, wrist = self.kinematics.link_positions(side, q, arm_links(side))
        f = np.linspace(0.0, 1.0, 5)[:, None]
        return np.vstack([shoulder + f * (elbow - shoulder), elbow + 0.75 * f * (wrist - elbow)])

    def step(self, side: str, q: np.ndarray, target, orn):
        """One damped least-squares step from ``q`` toward ``target`` with ``orn``.
        Returns (new q, or ``q`` itself once there; the tool position and the orientation
        error (rad) at ``q``)."""
        lower, upper = self.limits[side]
        pos, cur = self.tool(side, q)
        axis, angle = rotation_error(cur, orn)
        # (the same arithmetic as whole-array numpy, in fewer calls: a step runs ~200
        # times per behavior's plan)
        error = np.array([t - p for t, p in zip(target, pos.tolist(), strict=True)]
                         + [ROT_WEIGHT * a * angle for a in axis.tolist()])  # fmt: skip
        if np.linalg.norm(error[:3]) < 0.001 and abs(angle) < 0.01:
            return q, pos, abs(float(angle))
        jac = self.kinematics.jacobian(side, q)
        jac[3:] *= ROT_WEIGHT
        pinv = jac.T @ np.linalg.inv(jac @ jac.T + _DAMPED)
        null = (_IDENTITY - pinv @ jac) @ (POSTURE_GAIN * (READY - q))
        return np.minimum(np.maximum(q + pinv @ error + null, lower), upper), pos, abs(float(angle))

    def _iterate(self, side: str, q: np.ndarray, target, orn, iterations: int) -> Solution:
        """Up to ``iterations`` steps; stops early once there, or once ``STALL`` steps
        gained less than ``STALL_GAIN`` m (the arm is against its limits)."""
        errors = []
        for _ in range(iterations):
            new, pos, _ = self.step(side, q, target, orn)
            if new is q:
                break
            q = new
            errors.append(float(np.linalg.norm(np.asarray(target) - pos)))
            if len(errors) > STALL and errors[-STALL - 1] - errors[-1] < STALL_GAIN:
                break
        pos, cur = self.tool(side, q)
        angle = abs(float(rotation_error(cur, orn)[1]))
        return Solution(q, pos, float(np.linalg.norm(np.asarray(target) - pos)), angle)

    # --- dry runs -----------------------------------------------------------------------

    def solve(self, side: str, target, orn) -> Solution:
        """Joint angles that put the tool at ``target`` (m, robot frame) with ``orn``
        (x, y, z, w), from the READY posture: where a new behavior's path begins."""
        return self._iterate(side, READY.copy(), target, orn, ITERATIONS)

    def line(self, side: str, q0: np.ndarray, target, orn) -> Line:
        """The hand's straight line from where it is at ``q0`` to ``target``: a waypoint
        every ``STEP`` m, each solved from the last (as a servo moving along it would)."""
        start, _ = self.tool(side, q0)
        target = np.asarray(target, dtype=float)
        legs = max(1, int(np.ceil(np.linalg.norm(target - start) / STEP)))
        q, qs, points, errors, turns = np.array(q0, dtype=float), [], [], [], []
        for k in range(1, legs + 1):
            point = start + (k / legs) * (target - start)
            steps = ITERATIONS if k == legs else WAYPOINT_ITERATIONS
            solution = self._iterate(side, q, point, orn, steps)
            q = solution.q
            qs.append(q)
            points.append(point)
            errors.append(solution.position_error)
            turns.append(solution.rotation_error)
        return Line(qs, points, errors, turns, solution, np.array(q0, dtype=float), start)

    @staticmethod
    def park(side: str) -> np.ndarray:
        """The parked posture (rad) of an arm (``PARK``)."""
        q = PARK.copy()
        if side == "l":
            q[3] = -q[3]  # shoulder roll: both arms share its axis, so out is the other way
        return q

    def close(self) -> None:
        self.kinematics.close()
