"""How a push or the pull would move an object, in words (bus-free): the likeliest effect
and the adverbs the concept service learned for the move (``core.motion``: near or far,
sliding or rolling, smoothly or jerkily).

"If I push object 2 left, it will most likely move left (93 %), rolling far, smoothly
(rolling 97 %, far 71 %, smoothly 90 %)." When the likeliest effect is no move the adverbs
are said of the move as it would go if there were one.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from bus_schema.sim import EFFECTS
from core.motion import MOVES, MOVING
from services.language.terms import EFFECT_WORDS, Refusal, percent

#: the words said, in this order (pairs missing from the model are left out)
ORDER = ("sliding-rolling", "near-far", "smoothly-jerkily")
SAID = {"near": "a short way", "far": "far"}  # the rest are said as they are


def how_text(
    object_id: int,
    behavior: str,
    effects: np.ndarray,
    adverbs: Callable[[str], dict[str, tuple[str, float]]],
) -> str:
    """One behavior's sentence: ``effects`` its 8 effect probabilities (``EFFECTS``
    order), ``adverbs(behavior)`` per adverb pair the word and its confidence."""
    if behavior not in MOVING:
        raise Refusal(
            f"I learned how pushes and pulls move things, not how a {behavior} does "
            "(grasps lift them): ask, say, 'how will it move if I push it left?'"
        )
    words = adverbs(behavior)
    said = [(p, *words[p]) for p in ORDER if p in words]
    if not said:
        raise Refusal(f"I have not learned how a {behavior} moves things yet.")
    first = int(np.argmax(effects))
    spoken = {p: SAID.get(w, w) for p, w, _ in said}
    manner = " ".join(spoken[p] for p in ORDER[:2] if p in spoken)
    if ORDER[2] in spoken:
        manner = f"{manner}, {spoken[ORDER[2]]}" if manner else spoken[ORDER[2]]
    sure = ", ".join(f"{w} {percent(c)}" for _, w, c in said)
    verb = behavior.split("-")[0]
    where = {"push-left": " left", "push-right": " right", "push-forward": " forward"}.get(
        behavior, ""
    )
    text = (
        f"If I {verb} object {object_id}{where}, it will most likely "
        f"{EFFECT_WORDS[EFFECTS[first]]} ({percent(effects[first])})"
    )
    if EFFECTS[first] in MOVES:
        return f"{text}, {manner} ({sure})."
    return f"{text}; if it moves at all: {manner} ({sure})."
