"""What the page draws over the Kinect's image, made bus-free: perception's boxes projected
into the image and each given the number and words the language service uses.

A box is perception's (x, y, z, theta, dim_x, dim_y, dim_z) in the robot frame (m; z the
box's centre, dim_x along theta); the camera's pose is the calibration's camera-to-robot
transform and its pinhole intrinsics come with every frame (services/kinect).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from services.common.transform import Pinhole

#: m: a stream box this near the box a label was made for is that label's object, when
#: perception's track id changed in between (half the smallest catalogue object's size)
RELABEL_RADIUS = 0.05


def box_corners(box: Sequence[float]) -> np.ndarray:
    """The 8 corners (8 x 3, robot frame) of an oriented box: bottom four, then top four,
    each counter-clockwise seen from above."""
    x, y, z, theta, dx, dy, dz = (float(v) for v in box[:7])
    c, s = math.cos(theta), math.sin(theta)
    footprint = [(-dx / 2, -dy / 2), (dx / 2, -dy / 2), (dx / 2, dy / 2), (-dx / 2, dy / 2)]
    ring = [(x + c * a - s * b, y + s * a + c * b) for a, b in footprint]
    return np.array([(px, py, z + h) for h in (-dz / 2, dz / 2) for px, py in ring])


def project(
    points: np.ndarray, camera_to_robot: np.ndarray, intrinsics: Pinhole
) -> np.ndarray | None:
    """Pixels (n x 2: u right, v down) of robot-frame points; None when any point is
    behind the camera or too near it (1 cm) to project."""
    robot_to_camera = np.linalg.inv(camera_to_robot)
    homogeneous = np.c_[points, np.ones(len(points))]
    cam = homogeneous @ robot_to_camera.T
    if (cam[:, 2] < 0.01).any():
        return None
    u = intrinsics.fx * cam[:, 0] / cam[:, 2] + intrinsics.cx
    v = intrinsics.fy * cam[:, 1] / cam[:, 2] + intrinsics.cy
    return np.c_[u, v]


@dataclass
class Label:
    """The language's words for one object: its number (the simulator's id, as the
    language uses it), noun and adjectives with their probabilities, and where perception
    saw it when the words were made (track id, box)."""

    number: int
    noun: str
    confidence: float
    certainty: str = "sure"
    adjectives: dict[str, str] = field(default_factory=dict)
    confidences: dict[str, float] = field(default_factory=dict)
    stale: bool = False
    track: int = -1
    box: list[float] = field(default_factory=list)

    def text(self) -> str:
        """``3 ball 92 %`` (no words learned yet: just the number)."""
        if not self.noun or self.confidence <= 0:
            return f"{self.number}"
        return f"{self.number} {self.noun} {round(100 * self.confidence)} %"


class Labeller:
    """Which stream box is which numbered object. Labels come from the language's table
    (``update``); each stream box takes the label made for its track id, or, when the
    track is new (perception lost and found it), that of the label whose box was within
    ``RELABEL_RADIUS`` of it; the track id is remembered, so a box that moves (a push)
    keeps its label while perception tracks it."""

    def __init__(self) -> None:
        self.labels: dict[int, Label] = {}  # number -> label
        self.by_track: dict[int, int] = {}  # perception track id -> number

    def update(self, labels: Sequence[Label]) -> None:
        self.labels = {label.number: label for label in labels}
        self.by_track = {lb.track: lb.number for lb in labels if lb.track >= 0}

    def assign(self, objects: Sequence[tuple[int, Sequence[float]]]) -> dict[int, Label]:
        """Stream objects (track id, box) -> their label, for those that have one."""
        out: dict[int, Label] = {}
        taken = set()
        for track, _ in objects:
            number = self.by_track.get(track)
            if number in self.labels and number not in taken:
                out[track] = self.labels[number]
                taken.add(number)
        for track, box in objects:
            if track in out:
                continue
            best, best_d = None, RELABEL_RADIUS
            for number, label in self.labels.items():
                if number in taken or len(label.box) < 2:
                    continue
                d = math.dist(box[:2], label.box[:2])
                if d < best_d:
                    best, best_d = number, d
            if best is not None:
                out[track] = self.labels[best]
                taken.add(best)
                self.by_track[track] = best
        return out


def overlay(
    objects: Sequence[tuple[int, Sequence[float]]],
    labels: Mapping[int, Label],
    camera_to_robot: np.ndarray | None,
    intrinsics: Pinhole | None,
) -> list[dict]:
    """What the page draws per stream object: its track id, the 8 projected corners
    (``corners``: [[u, v], ...], empty when it cannot be projected: no calibration yet),
    the label's anchor (``u``, ``v``: above the box's top), and its label's number, text
    and words (none: ``number`` -1)."""
    out = []
    for track, box in objects:
        corners = None
        if camera_to_robot is not None and intrinsics is not None:
            corners = project(box_corners(box), camera_to_robot, intrinsics)
        label = labels.get(track)
        item: dict = {
            "track": track,
            "corners": [] if corners is None else np.round(corners, 1).tolist(),
            "u": -1.0 if corners is None else round(float(corners[:, 0].mean()), 1),
            "v": -1.0 if corners is None else round(float(corners[:, 1].min()), 1),
            "number": -1 if label is None else label.number,
            "text": f"? (track {track})" if label is None else label.text(),
        }
        if label is not None:
            item["noun"] = label.noun
            item["confidence"] = round(label.confidence, 3)
            item["certainty"] = label.certainty
            item["adjectives"] = {
                p: [w, round(label.confidences.get(p, 0.0), 3)]
                for p, w in sorted(label.adjectives.items())
            }
            item["stale"] = label.stale
        out.append(item)
    return out
