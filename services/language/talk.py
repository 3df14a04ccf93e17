"""The clauses answered without looking at the table (bus-free): a cancellation ("don't push
the ball", "stop", "never mind": acknowledged, nothing moves) and a greeting or thanks."""

from __future__ import annotations

from services.language.meaning import Meaning, ref_words
from services.language.terms import EFFECT_WORDS, doing

#: the kinds answered here: no look at the table, no object resolved
KINDS = ("cancel", "social")
GREETING = (
    "Hello! Ask me about the objects on the table ('what is object 1?', 'which one is the "
    "tallest?') or tell me to push, pull or grasp one."
)


def answer(meaning: Meaning, text: str = "") -> str:
    """The answer to a ``cancel`` or ``social`` clause; ``text``: the sentence as read (a
    thanks is told from a greeting by it)."""
    if meaning.kind == "social":
        thanked = {"thank", "thanks"} & set(text.split())
        return "You are welcome." if thanked else GREETING
    what = ref_words(meaning.ref) if meaning.ref is not None else "it"
    if meaning.behavior:
        return f"All right: I will not {doing(meaning.behavior, what)}."
    if meaning.effect:
        return f"All right: I will not make {what} {EFFECT_WORDS[meaning.effect]}."
    if meaning.ref is not None:
        return f"All right: I will leave {what} alone."
    return "All right: I will not move anything."
