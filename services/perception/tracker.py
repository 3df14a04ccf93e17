"""Identification of objects across frames (thesis 3.1.4): volume overlap plus per-dimension
size similarity, matched one-to-one (Hungarian method, scipy's linear_sum_assignment).

A box that overlaps nothing (an object pushed between two snapshots) still matches a track
of the same size within ``reach`` metres. An object knocked over keeps its three extents,
only in another order: its box matches by the extents sorted, at ``FALLEN`` of the weight
of an upright match, so where both could match, the upright one wins (issue 43: 61 of a
run's 1,239 pushes lost the object they knocked over to a new track). A track seen within
the last ``RECENT`` frames and matched to nothing now takes a box new in this frame whose
extents (sorted) are ``REFOUND`` alike, however far it went: a tall object pushed, fallen
and rolled beyond the reach's decay (still 47 of 1,239 without this). A track with no
match this frame is reported absent (presence 0) and kept, so an object that comes back
(the hand passed) keeps its id.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.optimize import linear_sum_assignment

from core.matching import extents_similarity, size_similarity

MIN_SCORE = 0.25
FALLEN = 0.9  # a match by sorted extents (the object on its side) weighs this much
REFOUND = 0.5  # extents alike enough for a track just lost and a box just new to be one
RECENT = 150  # frames: "just lost" (10 s of a 15 Hz stream, a behavior's length)


@dataclasses.dataclass
class Track:
    id: int
    box: np.ndarray  # x, y, z, theta, dim_x, dim_y, dim_z
    missing: int = 0


def _aabb(box: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x, y, z, theta, dx, dy, dz = box
    c, s = abs(np.cos(theta)), abs(np.sin(theta))
    half = np.array([(c * dx + s * dy) / 2, (s * dx + c * dy) / 2, dz / 2])
    centre = np.array([x, y, z])
    return centre - half, centre + half


def overlap(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of the two boxes' axis-aligned hulls (0..1)."""
    (alo, ahi), (blo, bhi) = _aabb(a), _aabb(b)
    inter = np.prod(np.clip(np.minimum(ahi, bhi) - np.maximum(alo, blo), 0, None))
    union = np.prod(ahi - alo) + np.prod(bhi - blo) - inter
    return float(inter / union) if union > 0 else 0.0


def score(track: Track, box: np.ndarray, reach: float) -> float:
    iou = overlap(track.box, box)
    size = max(size_similarity(track.box, box), FALLEN * extents_similarity(track.box, box))
    if iou > 0:
        return 0.5 * iou + 0.5 * size
    distance = float(np.linalg.norm(track.box[:2] - box[:2]))
    return 0.6 * size * max(0.0, 1 - distance / reach)


class Tracker:
    def __init__(self, reach: float = 0.5):
        self.reach = reach
        self.tracks: list[Track] = []
        self._next = 1

    def reset(self) -> None:
        self.tracks.clear()
        self._next = 1

    def update(self, boxes: list[np.ndarray]) -> tuple[dict[int, int], list[int]]:
        """Match this frame's boxes to the tracks.

        Returns (box index -> track id) and the ids of tracks not seen in this frame.
        """
        assigned: dict[int, int] = {}
        recent = [t for t in self.tracks if t.missing <= RECENT]  # lost during a behavior
        if self.tracks and boxes:
            cost = np.array([[1 - score(t, b, self.reach) for b in boxes] for t in self.tracks])
            self._take(cost, boxes, self.tracks, list(range(len(boxes))), MIN_SCORE, assigned)
        # a track seen lately and a box new in this frame, of its extents however far (a
        # tall object pushed, fallen and rolled beyond the reach's decay): the same object
        lost = [t for t in recent if t.id not in assigned.values()]
        new = [i for i in range(len(boxes)) if i not in assigned]
        if lost and new:
            cost = np.array([[1 - extents_similarity(t.box, boxes[i]) for i in new] for t in lost])
            self._take(cost, boxes, lost, new, REFOUND, assigned)
        for i, box in enumerate(boxes):
            if i not in assigned:
                self.tracks.append(Track(self._next, box))
                assigned[i] = self._next
                self._next += 1
        seen = set(assigned.values())
        absent = []
        for track in self.tracks:
            if track.id not in seen:
                track.missing += 1
                absent.append(track.id)
        return assigned, absent

    @staticmethod
    def _take(cost, boxes, tracks, columns, least: float, assigned: dict[int, int]) -> None:
        """The one-to-one matches (Hungarian) of ``tracks`` to the boxes ``columns`` whose
        score (1 - cost) is ``least`` or more: the track takes the box."""
        rows, cols = linear_sum_assignment(cost)
        for r, c in zip(rows, cols, strict=True):
            if 1 - cost[r, c] >= least:
                tracks[r].box = boxes[columns[c]]
                tracks[r].missing = 0
                assigned[columns[c]] = tracks[r].id
