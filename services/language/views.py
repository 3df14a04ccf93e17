"""Which perceived object is each object the user numbers, and the views its words come
from (bus-free).

``match``: the user's object numbers are the simulator's; each is given the perceived box
nearest it one-to-one (``core.matching.assign``), and none where that box also covers
another object's place: two objects touching are one blob to perception's segmentation, and
the blob's features describe neither (after "push object 4 right" knocked object 3 against
object 2, both were described by that blob before this rule).

``Tracks``: per object, the views (feature vectors) seen since it last moved, newest last,
at most ``VIEWS``; a view whose box moved more than ``MOVED`` or changed size (``SAME_SIZE``,
the perception tracker's size similarity) starts the track again. Its words are the mean of
the models' probabilities over the views (the concept service's classify op, given the
views), so one noisy snapshot does not rename an object that did not move.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from core.matching import MATCH_RADIUS, assign, covers, size_similarity

VIEWS = 10  # the views one object's words are fused from (the newest)
MOVED = 0.02  # m: a box whose centre moved this far is of an object that moved
SAME_SIZE = 0.7  # a box less like the last one than this (min/max per side) is another view
TOUCH = 0.005  # m: a box within this of another object's place covers it


def match(positions: Sequence[Sequence[float]], perceived: Sequence) -> list:
    """Per position (x, y), the perceived object (``.box``) that is its alone, or None."""
    found = assign(positions, perceived, MATCH_RADIUS)
    out = []
    for k, item in enumerate(found):
        shared = item is not None and any(
            covers(item.box, p, TOUCH) for j, p in enumerate(positions) if j != k
        )
        out.append(None if shared else item)
    return out


@dataclasses.dataclass
class NameTrack:
    """``said``: per target (noun, each pair), the word last said of the object."""

    box: np.ndarray
    views: list[np.ndarray]
    said: dict[str, str] = dataclasses.field(default_factory=dict)


def keep_said(said: str | None, probabilities: dict[str, float], margin: float) -> str:
    """The word to say now: the likeliest, unless a word said before is still within
    ``margin`` of it (then that one: a rival the robot cannot tell apart from it does not
    rename an object; ``terms.TELL`` is the margin)."""
    best = max(probabilities, key=lambda w: probabilities[w])
    if said in probabilities and probabilities[best] - probabilities[said] < margin:
        return said
    return best


class Tracks:
    """The views of every object on the table (by a key of the caller's: the user's
    number and the object spawned under it)."""

    def __init__(self) -> None:
        self._tracks: dict = {}

    def get(self, object_id) -> NameTrack | None:
        return self._tracks.get(object_id)

    def update(self, seen: dict) -> None:
        """One look: per object, what perception saw of it alone (``.box``, ``.features``),
        or None (its track kept as it was)."""
        for object_id, item in seen.items():
            if item is None:
                continue
            box, features = np.array(item.box), np.array(item.features)
            track = self._tracks.get(object_id)
            if track is None or moved(track.box, box):
                self._tracks[object_id] = NameTrack(box, [features])
                continue
            track.box = box
            track.views = [*track.views, features][-VIEWS:]

    def keep(self, object_ids: set) -> None:
        """Forget the objects no longer on the table."""
        for object_id in set(self._tracks) - object_ids:
            del self._tracks[object_id]


def moved(before: np.ndarray, after: np.ndarray) -> bool:
    """Whether two boxes are of an object that moved (or of something else)."""
    shift = float(np.hypot(*(after[:2] - before[:2])))
    return shift > MOVED or size_similarity(before, after) < SAME_SIZE
