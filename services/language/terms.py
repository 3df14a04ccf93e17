"""What the language service's answers are made of (bus-free): the table as the robot knows
it (``Seen``), the words for effects, how a sentence is refused or asked back, and the
``Robot`` protocol through which it knows and does things (the service implements it
over the bus, the unit tests over a fake table)."""

from __future__ import annotations

import contextlib
import dataclasses
from typing import Protocol

import numpy as np

from core.vocabulary import NOUNS, PAIR_OF, PAIRS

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


#: How sure a word is said (the rule fixed before any stability or accuracy figure): the
#: likeliest word at ``SURE_WORD`` or more is said plainly; the two likeliest closer than
#: ``TELL`` cannot be told apart ("a box or a ball"; an adjective pair is left out of the
#: description); in between, "probably".
SURE_WORD = 0.75
TELL = 0.15


def certainty(p: float, runner_up: float) -> str:
    """``sure``, ``probably`` or ``unsure`` for a word of probability ``p`` whose next
    likeliest rival has ``runner_up``."""
    if p - runner_up < TELL:
        return "unsure"
    return "sure" if p >= SURE_WORD else "probably"


@dataclasses.dataclass
class Seen:
    """An object on the table as the robot knows it. ``noun`` and ``adjectives``: the
    likeliest word and its probability; ``noun_alt``: the runner-up noun; ``stale``: not
    seen clearly now (touching another object, hidden), its words from its last views;
    ``views``: how many snapshots its words were fused from; ``at``: where perception sees
    it now (its box's centre, x and y in the robot's frame, m; None: not seen alone), what
    a reference by place is told from (never the simulator's pose)."""

    id: int
    position: tuple[float, float]
    features: np.ndarray | None
    noun: tuple[str, float] = ("thing", 0.0)
    adjectives: dict[str, tuple[str, float]] = dataclasses.field(default_factory=dict)
    noun_alt: tuple[str, float] = ("", 0.0)
    stale: bool = False
    views: int = 1
    at: tuple[float, float] | None = None

    def said_noun(self) -> str:
        """The noun as the port says it: a learned noun, or "" (the contract's no-word)
        for an object not named yet (``noun`` is then the placeholder "thing")."""
        return self.noun[0] if self.noun[0] in NOUNS else ""

    def noun_certainty(self) -> str:
        return certainty(self.noun[1], self.noun_alt[1]) if self.noun_alt[0] else "sure"

    def adjective_certainty(self, pair: str) -> str:
        p = self.adjectives[pair][1]
        return certainty(p, 1.0 - p)

    def words(self) -> tuple[str, bool]:
        """The description's words ("edgy short box", "short box or ball") and whether
        any of them is only probable."""
        kept = [p for p in PAIRS if p in self.adjectives]
        kept = [p for p in kept if self.adjective_certainty(p) != "unsure"]
        probable = any(self.adjective_certainty(p) == "probably" for p in kept)
        noun = self.noun[0]
        how = self.noun_certainty()
        if how == "unsure":
            noun = f"{self.noun[0]} or {self.noun_alt[0]}"
        probable = probable or how == "probably"
        return " ".join([*(self.adjectives[p][0] for p in kept), noun]), probable

    def description(self) -> str:
        words, probable = self.words()
        article = "an" if words[0] in "aeiou" else "a"
        return f"object {self.id} ({'probably ' if probable else ''}{article} {words})"

    def is_noun(self, asked: str) -> str:
        """ "Is it a NOUN?": yes where its likeliest noun is the one asked, no where it is
        another, "I cannot tell" where the noun asked is one of two too close to tell apart."""
        noun, conf = self.noun
        said = f"{noun} {percent(conf)}"
        lead = "Yes" if noun == asked else "No"
        if self.noun_certainty() == "unsure":
            said += f", {self.noun_alt[0]} {percent(self.noun_alt[1])}: I cannot tell which"
            lead = "I cannot tell" if asked in (noun, self.noun_alt[0]) else "No"
        words = self.description()[len(f"object {self.id} (") : -1]
        return f"{lead}: object {self.id} is {words} ({said})."

    def sentence_start(self) -> str:
        """The description opening a sentence: "Object 2 (a tall box)"."""
        text = self.description()
        return text[0].upper() + text[1:]

    def has(self, adjective: str) -> bool:
        pair = PAIR_OF[adjective]
        return pair in self.adjectives and self.adjectives[pair][0] == adjective


class Clarify(Exception):
    """The sentence needs an answer from the user first (an ambiguous reference, say).
    ``path``: where in the clause the reference asked about sits, so that a reply naming
    one object fills that place: () the clause's object, ("tool",) the one pushed with,
    ("ref", "near") the box of "the ball next to the box" (``meaning.replaced_at``)."""

    def __init__(self, text: str, path: tuple[str, ...] = ()):
        super().__init__(text)
        self.path = path

    def within(self, *outer: str) -> Clarify:
        """The same question, asked about a reference inside ``outer``."""
        return Clarify(str(self), (*outer, *self.path))


@contextlib.contextmanager
def asking_within(field: str):
    """A question back raised inside is about the reference in ``field`` of the clause (or
    of the reference) being resolved (``Clarify.path``)."""
    try:
        yield
    except Clarify as exc:
        raise exc.within(field) from None


class Refusal(Exception):
    """Nothing to do: say why (no such object, nothing learned yet ...)."""


SURE = 0.3  # a behavior that gives an effect this often is the way to it, without a plan
TIE = 0.02  # two objects whose degrees of an adjective differ by less are asked about


def degree(seen: Seen, adjective: str) -> float:
    """How ``adjective`` the adjective model calls the object: its confidence when its
    label is that adjective, one minus it when the label is the pair's other word."""
    label, conf = seen.adjectives[PAIR_OF[adjective]]
    return conf if label == adjective else 1.0 - conf


def doing(behavior: str, what: str) -> str:
    """A behavior done to ``what``, as said: "push object 2 left", "grasp it from the top",
    "pull the ball"."""
    if behavior.endswith("-grasp"):
        return f"grasp {what} from the {behavior.split('-')[0]}"
    head, _, tail = behavior.partition("-")
    return f"{head} {what} {tail}".rstrip()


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
