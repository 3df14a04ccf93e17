"""References by place (bus-free): of the objects a description fits, the one on the left,
nearest the robot, in the middle, next to another, on one side of it or between two,
told from where perception sees each now (``Seen.at``), never from the simulator's poses.

The robot's own frame (the contract's, as the moves say it): x points behind the robot,
so the table lies at x < 0 and "forward" is -x; y points to its right, so "left" is -y.
"Nearest" and "farthest" are the distance from the robot's base (the origin) on the table's
plane. The person's words ("my left", "nearest to me") are turned into these by the
grammar. Two objects whose places differ by less than ``TIE`` are asked back, as a near
tie of an adjective is.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from bus_schema.language import Ref
from services.language.terms import Clarify, Refusal, Seen, asking_within

#: m: places closer than this are not told apart (about half a small object's width; a box
#: centre as perception sees it moves by ~1 cm between snapshots)
TIE = 0.03
#: how the robot says a place back
ON = {"left": "on the left", "right": "on the right", "nearest": "nearest to me",
      "farthest": "farthest from me", "middle": "in the middle"}  # fmt: skip
OF = {"left": "to the left of", "right": "to the right of", "nearest": "in front of",
      "farthest": "behind"}  # fmt: skip
#: per place, how much so an object at (x, y) is: the larger, the more
SO: dict[str, Callable[[tuple[float, float]], float]] = {
    "left": lambda p: -p[1],
    "right": lambda p: p[1],
    "nearest": lambda p: -math.hypot(*p),
    "farthest": lambda p: math.hypot(*p),
}


def placed(ref: Ref) -> bool:
    """Whether ``ref`` says where its object is."""
    return bool(ref.place or ref.near or ref.between)


def apart(a: Seen, b: Seen) -> float:
    return math.dist(a.at, b.at)


def pick(ref: Ref, found: list[Seen], anchor: Callable[[Ref], Seen]) -> Seen:
    """The one of ``found`` (the objects the rest of ``ref`` describes) at ``ref``'s place;
    ``anchor`` resolves the objects the place is told from ("the box" of "next to the
    box"). Raises ``Refusal`` when none is there, ``Clarify`` on a near tie."""
    seen = [s for s in found if s.at is not None]
    if not seen:
        raise Refusal("I cannot see any of them clearly enough to tell where it is.")
    if ref.near is not None:
        other = _anchored(anchor, ref.near, "near")
        ranked = _best_first((-apart(s, other), s) for s in seen if s.id != other.id)
        return _first(ranked, f"next to object {other.id}")
    if ref.between:
        a, b = (_anchored(anchor, r, f"between{k}") for k, r in enumerate(ref.between))
        if a.id == b.id:
            raise Refusal(f"Between object {a.id} and itself? Name two objects.")
        ranked = _best_first((-d, s) for s in seen if s.id not in (a.id, b.id)
                             if (d := _across(s, a, b)) is not None)  # fmt: skip
        return _first(ranked, f"between object {a.id} and object {b.id}")
    if ref.of is not None:
        other = _anchored(anchor, ref.of, "of")
        so = SO[ref.place]
        ranked = _best_first((-apart(s, other), s) for s in seen
                             if s.id != other.id and so(s.at) > so(other.at) + TIE / 2)  # fmt: skip
        return _first(ranked, f"{OF[ref.place]} object {other.id}")
    if ref.place == "middle":
        return _middle(seen)
    so = SO[ref.place]
    return _first(_best_first((so(s.at), s) for s in seen), ON[ref.place])


def _best_first(scored) -> list[tuple[float, Seen]]:
    """(how much so, object) pairs, the most so first."""
    return sorted(scored, key=lambda t: -t[0])


def _anchored(anchor: Callable[[Ref], Seen], ref: Ref, field: str) -> Seen:
    """The object a place is told from; a question back about it says where it sits."""
    with asking_within(field):
        seen = anchor(ref)
    if seen.at is None:
        raise Refusal(f"I cannot see object {seen.id} clearly enough to tell what is near it.")
    return seen


def _across(s: Seen, a: Seen, b: Seen) -> float | None:
    """How far ``s`` is from the line between ``a`` and ``b`` when it lies between them
    (its foot on the segment, and nearer the line than half their distance); else None."""
    (ax, ay), (bx, by), (sx, sy) = a.at, b.at, s.at
    length = math.dist(a.at, b.at)
    if length < TIE:
        return None
    t = ((sx - ax) * (bx - ax) + (sy - ay) * (by - ay)) / length**2
    off = abs((sx - ax) * (by - ay) - (sy - ay) * (bx - ax)) / length
    return off if 0.0 < t < 1.0 and off < length / 2 else None


def _first(ranked: list[tuple[float, Seen]], where: str) -> Seen:
    """The best of ``ranked`` ((how much so, object), best first); none: nothing ``where``;
    the first two within ``TIE``: asked back."""
    if not ranked:
        raise Refusal(f"I see nothing {where}.")
    if len(ranked) > 1 and ranked[0][0] - ranked[1][0] < TIE:
        a, b = ranked[0][1], ranked[1][1]
        raise Clarify(f"I cannot tell which is {where}: object {a.id} or object {b.id}?")
    return ranked[0][1]


def _middle(seen: list[Seen]) -> Seen:
    """The middle one from left to right: of an odd count, the one with as many on each
    side; of an even count the two middle ones are asked back."""
    row = sorted(seen, key=lambda s: s.at[1])
    if len(row) % 2:
        return row[len(row) // 2]
    a, b = row[len(row) // 2 - 1], row[len(row) // 2]
    raise Clarify(f"I cannot tell which is in the middle: object {a.id} or object {b.id}?")


def words(ref: Ref, said: Callable[[Ref], str]) -> str:
    """Where ``ref`` says its object is, as the robot says it back ("" if nowhere);
    ``said`` says an anchor ("next to object 2")."""
    if ref.near is not None:
        return f"next to {said(ref.near)}"
    if ref.between:
        return f"between {said(ref.between[0])} and {said(ref.between[-1])}"
    if ref.of is not None:
        return f"{OF[ref.place]} {said(ref.of)}"
    return ON.get(ref.place, "")
