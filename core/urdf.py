"""A URDF's kinematic tree and its visuals: forward kinematics without a physics engine.

What the Kinect's renderer and the calibration's body schema need of a URDF (the robot's,
or an object's): where every link is for given joint angles, and the primitive or mesh
shapes its visuals draw there. Joints: fixed, revolute, continuous, prismatic (origin xyz
and rpy, axis); visuals: box, cylinder, sphere, capsule, mesh (filename, scale), colour
from an inline or a named material. Frames as in the URDF specification (the child link's
frame is the joint's, moved by its angle); pybullet reports a base's pose at its centre of
mass, which ``base_from_com`` undoes.

Written here rather than taken from a URDF library: a pass over the tree is a few matrix
products, while yourdfpy (with trimesh) added 99 MB to a process and took 11 ms a pose
(2026-12-18, this machine), more than a whole ray-cast frame's budget.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np


@dataclasses.dataclass(frozen=True)
class Visual:
    """One visual of a link. kind: box | cylinder | sphere | capsule | mesh; dims: box full
    size (3), cylinder and capsule (radius, length), sphere (radius,), mesh scale (3);
    origin: its 4x4 pose in the link's frame; path: a mesh's file."""

    link: str
    kind: str
    dims: tuple[float, ...]
    origin: np.ndarray
    rgba: tuple[float, float, float, float]
    path: str = ""


@dataclasses.dataclass(frozen=True)
class Joint:
    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """3x3 rotation of URDF's fixed-axis roll, pitch, yaw: Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = (f(a) for a in (roll, pitch, yaw) for f in (np.cos, np.sin))
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])  # fmt: skip


def axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """3x3 rotation by ``angle`` (rad) about the unit ``axis`` (Rodrigues)."""
    x, y, z = axis
    c, s = np.cos(angle), np.sin(angle)
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + s * k + (1 - c) * (k @ k)


def _numbers(text: str | None, default: tuple[float, ...]) -> tuple[float, ...]:
    return tuple(float(v) for v in text.split()) if text else default


def _origin(element: ET.Element | None, scale: float = 1.0) -> np.ndarray:
    out = np.eye(4)
    if element is not None:
        out[:3, :3] = rpy_matrix(*_numbers(element.get("rpy"), (0.0, 0.0, 0.0)))
        out[:3, 3] = np.array(_numbers(element.get("xyz"), (0.0, 0.0, 0.0))) * scale
    return out


class Urdf:
    """A parsed URDF (``scale``: pybullet's globalScaling, applied to lengths and shapes)."""

    def __init__(self, path: str | Path, scale: float = 1.0):
        path = Path(path)
        root = ET.parse(path).getroot()
        colors = {
            m.get("name"): _numbers(m.find("color").get("rgba"), (0.7, 0.7, 0.7, 1.0))
            for m in root.findall("material")
            if m.find("color") is not None
        }
        self.joints: list[Joint] = []
        for j in root.findall("joint"):
            axis = np.array(_numbers(j.find("axis").get("xyz") if j.find("axis") is not None
                                     else None, (1.0, 0.0, 0.0)))  # fmt: skip
            self.joints.append(Joint(
                j.get("name"), j.get("type"), j.find("parent").get("link"),
                j.find("child").get("link"), _origin(j.find("origin"), scale),
                axis / max(np.linalg.norm(axis), 1e-12),
            ))  # fmt: skip
        children = {j.child for j in self.joints}
        links = [link.get("name") for link in root.findall("link")]
        self.root = next(n for n in links if n not in children)
        self.joints = self._ordered(self.joints)  # parents before children
        self.visuals = [
            v for link in root.findall("link") for v in _visuals(link, path, colors, scale)
        ]
        inertial = root.find(f"link[@name='{self.root}']/inertial/origin")
        self.base_from_com = np.linalg.inv(_origin(inertial, scale))

    def _ordered(self, joints: list[Joint]) -> list[Joint]:
        out, known = [], {self.root}
        pending = list(joints)
        while pending:
            ready = [j for j in pending if j.parent in known]
            if not ready:
                raise ValueError(f"joints not connected to {self.root!r}: {pending[0].name}")
            for j in ready:
                out.append(j)
                known.add(j.child)
                pending.remove(j)
        return out

    def link_poses(self, angles: dict[str, float], base: np.ndarray | None = None) -> dict:
        """Each link's 4x4 pose for the joint ``angles`` (rad; m for prismatic joints; a
        joint left out is at 0), the root link's frame at ``base`` (default identity)."""
        poses = {self.root: np.eye(4) if base is None else base}
        for j in self.joints:
            local = j.origin
            q = angles.get(j.name, 0.0)
            if j.kind in ("revolute", "continuous") and q:
                move = np.eye(4)
                move[:3, :3] = axis_angle(j.axis, q)
                local = local @ move
            elif j.kind == "prismatic" and q:
                move = np.eye(4)
                move[:3, 3] = j.axis * q
                local = local @ move
            poses[j.child] = poses[j.parent] @ local
        return poses


def _visuals(link: ET.Element, path: Path, colors: dict, scale: float) -> list[Visual]:
    out = []
    for v in link.findall("visual"):
        geometry = v.find("geometry")
        if geometry is None or len(geometry) == 0:
            continue
        shape = geometry[0]
        material = v.find("material")
        rgba = (0.7, 0.7, 0.7, 1.0)
        if material is not None:
            color = material.find("color")
            if color is not None:
                rgba = _numbers(color.get("rgba"), rgba)
            else:
                rgba = colors.get(material.get("name"), rgba)
        origin, kind, file = _origin(v.find("origin"), scale), shape.tag, ""
        if kind == "box":
            dims = tuple(s * scale for s in _numbers(shape.get("size"), (0.0,) * 3))
        elif kind in ("cylinder", "capsule"):
            dims = (float(shape.get("radius")) * scale, float(shape.get("length")) * scale)
        elif kind == "sphere":
            dims = (float(shape.get("radius")) * scale,)
        elif kind == "mesh":
            dims = tuple(s * scale for s in _numbers(shape.get("scale"), (1.0,) * 3))
            file = str((path.parent / shape.get("filename")).resolve())
        else:
            continue
        out.append(Visual(link.get("name"), kind, dims, origin, tuple(rgba), file))
    return out


def pose_matrix(pos, orn) -> np.ndarray:
    """4x4 of a position (m) and a unit quaternion (x, y, z, w)."""
    x, y, z, w = orn
    out = np.eye(4)
    out[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    out[:3, 3] = pos
    return out
