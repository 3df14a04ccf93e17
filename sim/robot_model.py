"""The iCub-proportioned upper body as a URDF built from primitives.

``python -m sim.robot_model`` (re)writes ``sim/assets/icub_upper_body.urdf``.

Frame: the iCub root frame (x backward, away from the table; y to the robot's right; z up),
origin at the waist. Lengths follow the iCub's published kinematics (Metta et al. 2010;
the iCub arm DH table): shoulders 0.11 m either side of the torso axis and 0.18 m above the
waist, upper arm 0.152 m, forearm 0.137 m, hand about 0.1 m from wrist to fingertip.
Joint limits are the iCub's ranges expressed on this model's axes. The hand is a palm with
a thumb and a finger pad that close on prismatic joints: fully open they are
``HAND_APERTURE`` apart, so an object wider than that cannot be grasped.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

ASSETS = Path(__file__).resolve().parent / "assets"
URDF = ASSETS / "icub_upper_body.urdf"

SHOULDER_Y = 0.11
SHOULDER_Z = 0.18
UPPER_ARM = 0.152
FOREARM = 0.137
PALM = 0.05
FINGER = 0.045
HAND_APERTURE = 0.10  # metres between thumb and finger pads, fully open

#: LED markers (VisualEyez stand-ins, thesis 3.1.4): name -> (parent link, position in the
#: parent's frame (m), colour). Visual only (they never touch anything); each a distinct
#: saturated colour so a camera can tell them apart.
MARKER_RADIUS = 0.01
MARKERS = {
    "led_chest_l": ("chest", (-0.047, -0.05, 0.06), (1.0, 0.0, 1.0)),
    "led_chest_r": ("chest", (-0.047, 0.05, 0.06), (0.0, 1.0, 1.0)),
    "led_chest_c": ("chest", (-0.047, 0.0, -0.01), (1.0, 1.0, 0.0)),
    "led_r_hand": ("r_hand", (-0.0135, 0.0, -0.025), (0.0, 1.0, 0.0)),
    "led_l_hand": ("l_hand", (-0.0135, 0.0, -0.025), (0.0, 0.0, 1.0)),
}

TORSO_JOINTS = [
    # name, axis, lower, upper (degrees)
    ("torso_yaw", "0 0 1", -50, 50),
    ("torso_pitch", "0 1 0", -70, 20),  # negative leans forward (toward -x)
]
ARM_JOINTS = [
    ("shoulder_pitch", "0 1 0", -30, 150),  # positive swings the arm forward
    ("shoulder_roll", "1 0 0", -90, 90),
    ("shoulder_yaw", "0 0 1", -80, 80),
    ("elbow", "0 1 0", 0, 106),  # iCub elbow: 15.5-106 degrees of flexion
    ("wrist_prosup", "0 0 1", -60, 60),
    ("wrist_pitch", "0 1 0", -80, 25),
    ("wrist_yaw", "1 0 0", -20, 25),
]


def chain(side: str) -> list[str]:
    """The names of the torso + arm chain's joints of one side ('r' or 'l'), base first:
    what the IK solves for."""
    return [n for n, *_ in TORSO_JOINTS] + [f"{side}_{n}" for n, *_ in ARM_JOINTS]


def tool_link(side: str) -> str:
    """The hand's tool frame: between the pads, where a grasped object sits."""
    return f"{side}_hand_tool"


#: The links whose frames ``sim.reach.ReachModel.arm_points`` reads: shoulder, elbow, wrist.
def arm_links(side: str) -> list[str]:
    return [f"{side}_shoulder_yaw_link", f"{side}_elbow_link", f"{side}_wrist_pitch_link"]


def hand_links(side: str) -> dict[str, str]:
    """The hand's links (the palm and the two pads) by the names touches are reported by."""
    return {f"{side}_hand": "palm", f"{side}_thumb": "thumb", f"{side}_fingers": "fingers"}


def pads(side: str) -> list[str]:
    """The two pads' slide joints (0 = open, HAND_APERTURE / 2 = closed)."""
    return [f"{side}_thumb_slide", f"{side}_fingers_slide"]


def _box(size: tuple[float, float, float], xyz=(0.0, 0.0, 0.0), rgba="0.8 0.8 0.8 1") -> str:
    s = " ".join(f"{v:.4f}" for v in size)
    o = " ".join(f"{v:.4f}" for v in xyz)
    return (
        f'<visual><origin xyz="{o}"/><geometry><box size="{s}"/></geometry>'
        f'<material name="{_material(rgba)}"><color rgba="{rgba}"/></material></visual>'
        f'<collision><origin xyz="{o}"/><geometry><box size="{s}"/></geometry></collision>'
    )


def _material(rgba: str) -> str:
    """A material name from its colour, the same in every process (no hash())."""
    return "m_" + rgba.replace(" ", "_").replace(".", "p")


def _capsule(radius: float, length: float, rgba="0.9 0.9 0.9 1") -> str:
    o = f"0 0 {-length / 2:.4f}"
    return (
        f'<visual><origin xyz="{o}"/><geometry><cylinder radius="{radius}" length="{length}"/>'
        f'</geometry><material name="arm"><color rgba="{rgba}"/></material></visual>'
        f'<collision><origin xyz="{o}"/><geometry><cylinder radius="{radius}" length="{length}"/>'
        f"</geometry></collision>"
    )


def _inertial(mass: float) -> str:
    i = mass * 1e-3
    return (
        f'<inertial><mass value="{mass}"/>'
        f'<inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>'
    )


def _link(name: str, body: str, mass: float) -> str:
    return f'<link name="{name}">{_inertial(mass)}{body}</link>'


def _joint(name, kind, parent, child, xyz, axis, lower, upper, effort=60.0, velocity=3.0) -> str:
    limit = (
        f'<limit lower="{lower:.4f}" upper="{upper:.4f}" effort="{effort}" velocity="{velocity}"/>'
    )
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}"/><axis xyz="{axis}"/>{limit}</joint>'
    )


def _arm(side: str) -> list[str]:
    sign = 1.0 if side == "r" else -1.0  # y points to the robot's right
    parts = []
    parent = "chest"
    offsets = [f"0 {sign * SHOULDER_Y:.3f} {SHOULDER_Z - 0.12:.3f}", "0 0 0", "0 0 0"]
    offsets += [f"0 0 {-UPPER_ARM}", "0 0 0", f"0 0 {-FOREARM}", "0 0 0"]
    bodies = {2: _capsule(0.028, UPPER_ARM), 4: _capsule(0.024, FOREARM)}
    for i, (name, axis, lo, hi) in enumerate(ARM_JOINTS):
        link = f"{side}_{name}_link"
        parts.append(_link(link, bodies.get(i, ""), 0.4 if i in bodies else 0.05))
        parts.append(
            _joint(
                f"{side}_{name}",
                "revolute",
                parent,
                link,
                offsets[i],
                axis,
                math.radians(lo),
                math.radians(hi),
            )
        )
        parent = link
    palm = f"{side}_hand"
    parts.append(_link(palm, _box((0.025, 0.05, PALM), (0, 0, -PALM / 2), "0.3 0.3 0.35 1"), 0.2))
    parts.append(
        f'<joint name="{side}_wrist_fixed" type="fixed"><parent link="{parent}"/>'
        f'<child link="{palm}"/><origin xyz="0 0 0"/></joint>'
    )
    # tool frame: the point between the finger pads where a grasped object sits
    parts.append(_link(f"{side}_hand_tool", "", 0.001))
    parts.append(
        f'<joint name="{side}_tool_fixed" type="fixed"><parent link="{palm}"/>'
        f'<child link="{side}_hand_tool"/><origin xyz="0 0 {-PALM - FINGER / 2}"/></joint>'
    )
    for finger, direction in (("thumb", -1.0), ("fingers", 1.0)):
        link = f"{side}_{finger}"
        pad = _box((0.02, 0.012, FINGER), (0, direction * 0.006, -FINGER / 2), "0.2 0.2 0.25 1")
        parts.append(_link(link, pad, 0.03))
        # joint value 0 = fully open (pads HAND_APERTURE apart); positive closes
        y0 = direction * HAND_APERTURE / 2
        parts.append(
            _joint(
                f"{side}_{finger}_slide",
                "prismatic",
                palm,
                link,
                f"0 {y0:.4f} {-PALM}",
                f"0 {-direction:.0f} 0",
                0.0,
                HAND_APERTURE / 2,
                effort=25.0,
                velocity=0.3,
            )
        )
    return parts


def urdf_text() -> str:
    parts = [
        '<?xml version="1.0"?>',
        '<robot name="icub_upper_body">',
        _link("root", _box((0.1, 0.16, 0.08), (0, 0, -0.04), "0.5 0.5 0.55 1"), 2.0),
    ]
    parent = "root"
    for name, axis, lo, hi in TORSO_JOINTS:
        link = f"{name}_link"
        parts.append(_link(link, "", 0.1))
        parts.append(
            _joint(
                name,
                "revolute",
                parent,
                link,
                "0 0 0",
                axis,
                math.radians(lo),
                math.radians(hi),
                effort=200.0,
            )
        )
        parent = link
    parts.append(_link("chest", _box((0.09, 0.16, 0.14), (0, 0, 0.05), "0.85 0.85 0.85 1"), 1.5))
    parts.append(
        '<joint name="chest_fixed" type="fixed"><parent link="torso_pitch_link"/>'
        '<child link="chest"/><origin xyz="0 0 0.12"/></joint>'
    )
    parts += _arm("r") + _arm("l")
    for name, (parent_link, xyz, rgb) in MARKERS.items():
        color = " ".join(str(c) for c in rgb) + " 1"
        parts.append(
            f'<link name="{name}">{_inertial(0.001)}'
            f'<visual><geometry><sphere radius="{MARKER_RADIUS}"/></geometry>'
            f'<material name="{name}"><color rgba="{color}"/></material></visual></link>'
        )
        parts.append(
            f'<joint name="{name}_fixed" type="fixed"><parent link="{parent_link}"/>'
            f'<child link="{name}"/><origin xyz="{" ".join(str(v) for v in xyz)}"/></joint>'
        )
    parts.append("</robot>")
    return "\n".join(parts) + "\n"


def write_if_stale() -> Path:
    """Rewrite the URDF when this module's description has changed."""
    text = urdf_text()
    if not URDF.exists() or URDF.read_text() != text:
        ASSETS.mkdir(parents=True, exist_ok=True)
        tmp = URDF.with_suffix(f".{os.getpid()}.tmp")  # processes may load it meanwhile
        tmp.write_text(text)
        tmp.replace(URDF)
    return URDF


if __name__ == "__main__":
    print(write_if_stale())
