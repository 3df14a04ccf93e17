"""What a clause means once parsed (``grammar.parse``): the object it refers to (``Ref``)
and its ``Meaning``, one of ``KINDS``."""

from __future__ import annotations

import dataclasses

from services.language.lexicon import SUPERLATIVE


@dataclasses.dataclass(frozen=True)
class Ref:
    """Which object: by number, "it", or by description (noun and adjectives)."""

    number: int | None = None
    it: bool = False
    noun: str = ""
    adjectives: tuple[str, ...] = ()
    most: str = ""  # "the tallest box", "the taller one": the one most ``most`` of those

    def words(self) -> str:
        if self.number is not None:
            return f"object {self.number}"
        if self.it:
            return "it"
        graded = (SUPERLATIVE[self.most],) if self.most else ()
        return " ".join(("the", *graded, *self.adjectives, self.noun or "one"))


#: every kind of clause the grammar's forms give (``Meaning.kind``); the answerer has one
#: method per kind (``answer.SCENE_ANSWERS`` and ``answer.OBJECT_ANSWERS``)
KINDS = (
    "what_is",
    "is_adj",
    "which",
    "which_most",
    "compare",
    "odd_one_out",
    "what_happens",
    "how_moves",
    "what_can",
    "act",
    "move",
    "effect",
)


@dataclasses.dataclass(frozen=True)
class Meaning:
    """One clause. kind: what_is, is_adj, which, which_most (the one most ``adjective``,
    of ``noun`` if given), compare (is ``ref`` more ``adjective`` than ``other``),
    odd_one_out (the object that does not belong), what_happens, how_moves (the manner
    of the move ``behavior`` would make), what_can, act, move, effect (make ``ref`` show
    ``effect``)."""

    kind: str
    ref: Ref | None = None
    adjective: str = ""
    noun: str = ""
    behavior: str = ""  # push-left ... ; "push" (no direction), "grasp" (either grasp)
    effect: str = ""
    directions: tuple[str, ...] = ()
    amounts: tuple[float, ...] = ()  # move: per direction, the step's multiple ("a bit": 0.5)
    other: Ref | None = None  # compare: the object ``ref`` is compared with
    tool: Ref | None = None  # act, move, what_happens: the object held to push with

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"no clause of kind {self.kind!r} (kinds: {', '.join(KINDS)})")
