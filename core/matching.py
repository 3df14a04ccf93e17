"""Which perceived object is the one meant: the one nearest a position on the table.

Perception tracks what it sees without knowing the simulator's ids, so the experiment, the
planner, the language service and the novel-object run each find the object they acted on
as the perceived box nearest where it is (or was placed). One radius for all of them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from typing import TypeVar

T = TypeVar("T")

#: Farther than this (m) from the position, what perception sees is something else: half
#: the smallest spacing of two objects on the table, twice the largest tracking error.
MATCH_RADIUS = 0.10


def nearest(
    items: Iterable[T],
    xy: Sequence[float],
    within: float | None = MATCH_RADIUS,
    where: Callable[[T], Sequence[float]] = lambda o: o.box,  # type: ignore[attr-defined]
) -> T | None:
    """The item whose ``where(item)[:2]`` is nearest ``xy``; None when there is none or
    the nearest is farther than ``within`` metres (None: no limit)."""
    best, best_d = None, math.inf
    for item in items:
        p = where(item)
        d = math.hypot(p[0] - xy[0], p[1] - xy[1])
        if d < best_d:
            best, best_d = item, d
    if best is None or (within is not None and best_d > within):
        return None
    return best
