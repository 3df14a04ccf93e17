"""The grammar's place phrases -> a ``Ref``'s place fields (issue 43): "the left one", "the
box on my right", "the one nearest to you", "the ball next to the box", "the one between
the ball and the cup", "the box behind the cup"; the rules of ``transform.ToMeaning`` for
them (a mixin), and how a place said before the noun is read. ``places`` resolves them."""

from __future__ import annotations

import dataclasses

from lark import Token

from services.language.lexicon import MIRROR
from services.language.meaning import Ref

#: a place said before the noun -> the contract's place ("the left one", "the far ball")
PLACE_SAID = {"leftmost": "left", "left": "left", "rightmost": "right", "right": "right",
               "nearest": "nearest", "closest": "nearest", "nearer": "nearest",
               "near": "nearest", "farthest": "farthest", "furthest": "farthest",
               "far": "farthest", "middle": "middle"}  # fmt: skip


@dataclasses.dataclass(frozen=True)
class Where:
    """Where an object is said to be while it is parsed (``Ref``'s place fields)."""

    place: str = ""
    of: Ref | None = None
    near: Ref | None = None
    between: tuple[Ref, ...] = ()

    def ref(self, **described) -> Ref:
        """The reference to the object described so, at this place."""
        return Ref(**described, place=self.place, of=self.of, near=self.near,
                   between=self.between)  # fmt: skip


class PlaceRules:
    """The place rules of the grammar (``ToMeaning``'s), each giving a ``Where``."""

    def where(self, items):
        return items[-1]

    def side(self, items):
        return Where(place=str(items[-1]))

    def side_mine(self, items):  # the person's own frame: they face the robot
        return Where(place=MIRROR[str(items[-1])])

    def from_me(self, items):  # "nearest to you", "farthest from you", "furthest away"
        return Where(place="nearest" if items[0].type == "CLOSEW" else "farthest")

    def far_mine(self, _):  # "nearest to me": across the table, the robot's farthest
        return Where(place="farthest")

    def near_mine(self, _):
        return Where(place="nearest")

    def middle(self, _):
        return Where(place="middle")

    def next_to(self, items):
        return Where(near=items[0])

    def between(self, items):
        return Where(between=tuple(items))

    def of_side(self, items):
        return Where(place=str(next(t for t in items if isinstance(t, Token))), of=items[-1])

    def behind(self, items):  # the far side of it, seen from the robot
        return Where(place="farthest", of=items[0])

    def in_front(self, items):
        return Where(place="nearest", of=items[0])
