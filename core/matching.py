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


def assign(
    positions: Sequence[Sequence[float]],
    items: Sequence[T],
    within: float = MATCH_RADIUS,
    where: Callable[[T], Sequence[float]] = lambda o: o.box,  # type: ignore[attr-defined]
) -> list[T | None]:
    """One item per position, one-to-one (the Hungarian method over the distances, scipy's
    linear_sum_assignment): two positions never get the same item, as ``nearest`` asked
    once per position can give them. None for a position with no item within ``within``
    metres, or whose items all went to positions nearer them."""
    out: list[T | None] = [None] * len(positions)
    if not positions or not items:
        return out
    from scipy.optimize import linear_sum_assignment

    far = 1e6
    cost = [[math.hypot(where(i)[0] - p[0], where(i)[1] - p[1]) for i in items] for p in positions]
    cost = [[d if d <= within else far for d in row] for row in cost]
    rows, cols = linear_sum_assignment(cost)
    for r, c in zip(rows, cols, strict=True):
        if cost[r][c] < far:
            out[r] = items[c]
    return out


def covers(box: Sequence[float], xy: Sequence[float], margin: float = 0.0) -> bool:
    """Whether the footprint of ``box`` (x, y, z, theta, dim_x, dim_y, dim_z) holds the
    point ``xy`` (grown by ``margin`` metres each side)."""
    dx, dy = xy[0] - box[0], xy[1] - box[1]
    c, s = math.cos(box[3]), math.sin(box[3])
    u, v = c * dx + s * dy, -s * dx + c * dy
    return abs(u) <= box[4] / 2 + margin and abs(v) <= box[5] / 2 + margin


def extents_similarity(a: Sequence[float], b: Sequence[float]) -> float:
    """How alike two boxes' three extents are whichever way up each box lies: the product
    of min/max over the sorted dimensions. 1 for a box and the same box on its side."""
    return math.prod(
        min(x, y) / max(x, y, 1e-6) for x, y in zip(sorted(a[4:7]), sorted(b[4:7]), strict=True)
    )


def size_similarity(a: Sequence[float], b: Sequence[float]) -> float:
    """How alike two boxes' sizes are: the product over the three dimensions of min/max
    (the horizontal ones sorted: yaw-free). 1 for the same size."""
    da = [*sorted(a[4:6]), a[6]]
    db = [*sorted(b[4:6]), b[6]]
    return math.prod(min(x, y) / max(x, y, 1e-6) for x, y in zip(da, db, strict=True))
