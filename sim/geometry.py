"""Rotations and rigid transforms in numpy, with pybullet's conventions (quaternions as
(x, y, z, w); Euler angles as roll, pitch, yaw about fixed x, y, z): the engine-neutral
part of ``sim`` does its geometry here, not through an engine's helpers."""

from __future__ import annotations

import math

import numpy as np


def quat_from_euler(euler) -> tuple[float, float, float, float]:
    """The quaternion (x, y, z, w) of roll, pitch, yaw (rad) applied about x, then y, then
    z (fixed axes: R = Rz(yaw) Ry(pitch) Rx(roll))."""
    roll, pitch, yaw = (float(a) for a in euler)
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def matrix_from_quat(q) -> np.ndarray:
    """The 3 x 3 rotation matrix of a quaternion (x, y, z, w)."""
    x, y, z, w = (float(v) for v in q)
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    return np.array(
        [
            [1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy)],
            [2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx)],
            [2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy)],
        ]
    )


def yaw_of(q) -> float:
    """The yaw (rad, about z) of a quaternion (x, y, z, w), as in roll, pitch, yaw."""
    x, y, z, w = (float(v) for v in q)
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def quat_multiply(a, b) -> tuple[float, float, float, float]:
    """The rotation ``a`` after ``b`` (a * b), quaternions (x, y, z, w)."""
    ax, ay, az, aw = (float(v) for v in a)
    bx, by, bz, bw = (float(v) for v in b)
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def quat_inverse(q) -> tuple[float, float, float, float]:
    x, y, z, w = (float(v) for v in q)
    return (-x, -y, -z, w)


def rotation_error(current, target) -> tuple[np.ndarray, float]:
    """The axis (unit, world frame) and angle (rad, in (-pi, pi]) that turn orientation
    ``current`` into ``target`` (quaternions x, y, z, w)."""
    dx, dy, dz, dw = quat_multiply(target, quat_inverse(current))
    dw = max(-1.0, min(1.0, dw))
    angle = 2.0 * math.acos(dw)
    s = math.sqrt(max(0.0, 1.0 - dw * dw))
    axis = np.array([1.0, 0.0, 0.0]) if s < 1e-12 else np.array([dx, dy, dz]) / s
    if angle > math.pi:
        angle -= 2 * math.pi
    return axis, angle


def transform(pos, orn, point) -> np.ndarray:
    """``point`` in the frame (pos, orn) expressed in the frame's parent."""
    return np.asarray(pos, dtype=float) + matrix_from_quat(orn) @ np.asarray(point, dtype=float)


def compose(pos_a, orn_a, pos_b, orn_b) -> tuple[np.ndarray, tuple]:
    """The pose b given in frame a, expressed in a's parent."""
    return transform(pos_a, orn_a, pos_b), quat_multiply(orn_a, orn_b)


def invert(pos, orn) -> tuple[np.ndarray, tuple]:
    inv = quat_inverse(orn)
    return -(matrix_from_quat(inv) @ np.asarray(pos, dtype=float)), inv
