"""What the language service's answers are made of (bus-free): the table as the robot knows
it (``Seen``), the words for effects, how a sentence is refused or asked back, and the
``Robot`` protocol through which it knows and does things (the service implements it
over the bus, the unit tests over a fake table)."""

from __future__ import annotations

import dataclasses
from typing import Protocol

import numpy as np

from core.vocabulary import PAIR_OF, PAIRS

EFFECT_WORDS = {
    "moved-left": "move left",
    "moved-right": "move right",
    "moved-forward": "move forward",
    "pulled": "come closer",
    "grasped": "be grasped",
    "knocked": "fall over",
    "disappeared": "disappear",
    "no-change": "not change",
}
PAST = {
    "moved-left": "it moved left",
    "moved-right": "it moved right",
    "moved-forward": "it moved forward",
    "pulled": "it came closer",
    "grasped": "I got it",
    "knocked": "it fell over",
    "disappeared": "it is gone",
    "no-change": "nothing changed",
}
STEP = 0.20  # m: "move it left" moves it this far
OFFSETS = {"left": (0.0, -STEP), "right": (0.0, STEP), "forward": (-STEP, 0.0), "back": (STEP, 0.0)}


@dataclasses.dataclass
class Seen:
    """An object on the table as the robot knows it."""

    id: int
    position: tuple[float, float]
    features: np.ndarray | None
    noun: tuple[str, float] = ("thing", 0.0)
    adjectives: dict[str, tuple[str, float]] = dataclasses.field(default_factory=dict)

    def description(self) -> str:
        words = [self.adjectives[p][0] for p in PAIRS if p in self.adjectives] + [self.noun[0]]
        article = "an" if words[0][0] in "aeiou" else "a"
        return f"object {self.id} ({article} {' '.join(words)})"

    def sentence_start(self) -> str:
        """The description opening a sentence: "Object 2 (a tall box)"."""
        text = self.description()
        return text[0].upper() + text[1:]

    def has(self, adjective: str) -> bool:
        pair = PAIR_OF[adjective]
        return pair in self.adjectives and self.adjectives[pair][0] == adjective


class Clarify(Exception):
    """The sentence needs an answer from the user first (an ambiguous reference, say)."""


class Refusal(Exception):
    """Nothing to do: say why (no such object, nothing learned yet ...)."""


SURE = 0.3  # a behavior that gives an effect this often is the way to it, without a plan
TIE = 0.02  # two objects whose degrees of an adjective differ by less are asked about


def degree(seen: Seen, adjective: str) -> float:
    """How ``adjective`` the adjective model calls the object: its confidence when its
    label is that adjective, one minus it when the label is the pair's other word."""
    label, conf = seen.adjectives[PAIR_OF[adjective]]
    return conf if label == adjective else 1.0 - conf


def percent(p: float) -> str:
    return f"{100 * p:.0f} %"


class Robot(Protocol):
    def effects(self, features: np.ndarray) -> dict[str, np.ndarray]:
        """Per behavior, the probabilities of the 8 effects (``EFFECTS`` order)."""

    def do(self, behavior: str, object_id: int) -> str:
        """Run a behavior on the object and let it settle: the effect label."""

    def tool_effects(self, features: np.ndarray, tool: np.ndarray) -> dict[str, np.ndarray]:
        """Per tool push, the probabilities of the 8 effects on the object of ``features``
        pushed with the object of ``tool``. Raises Refusal when no tool predictor is trained."""

    def do_with(self, behavior: str, object_id: int, tool_id: int) -> str:
        """Run a tool push on the object with the tool and let it settle: the effect label."""

    def move(
        self, object_id: int, dx: float, dy: float, tool_id: int = 0
    ) -> tuple[bool, list[str], str]:
        """Move the object by (dx, dy) m in steps (with ``tool_id``, the planner may push
        with that object): success, behaviors done, why not. Raises Refusal when it cannot
        even start."""

    def plan_effect(self, object_id: int, effect: str) -> list[str]:
        """Behaviors that bring ``effect`` about in steps; empty when none does."""

    def adverbs(self, features: np.ndarray, behavior: str) -> dict[str, tuple[str, float]]:
        """Per adverb pair, the word for how ``behavior`` would move the object of
        ``features`` and its confidence. Raises Refusal when none was learned."""

    def compare(self, a: np.ndarray, b: np.ndarray, adjective: str) -> dict[str, float]:
        """P(the object of features ``a`` is more ``adjective`` than that of ``b``) by each
        relative-adjective model (AS first). Raises Refusal when none was learned."""
