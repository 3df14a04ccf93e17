"""What a person typed, read the way they meant it before it is parsed (issue 43, item 3):
fillers dropped ("um", "ok so"), common verbs of handling objects read as the robot's own
("shove" is a push, "drag" a pull, "lift" a grasp), and a misspelt word read as the one known
word within a small edit distance (optimal string alignment, RapidFuzz's ``OSA``: a swap of
two letters is one edit). The reading says what it changed, so the answer can say it too.
A word that stays unknown is named back with the nearest words the robot knows.
"""

from __future__ import annotations

import dataclasses
import os
import re

from rapidfuzz import process
from rapidfuzz.distance import OSA

from core.vocabulary import NOUNS
from services.language.lexicon import (
    ADJECTIVES,
    DIRECTIONS,
    GRADED,
    KNOWN,
    PLURALS,
    normalise,
)

#: Sounds and discourse words that carry no request ("um, push the box", "ok so ...").
FILLERS = frozenset(
    ("um", "umm", "uh", "uhm", "er", "erm", "hmm", "ok", "okay", "alright", "so", "now",
     "well", "just", "hey", "oh")
)  # fmt: skip
#: Phrases that carry no request either ("what have you done so far?").
PHRASES = re.compile(r"\b(so far|for now|by the way)\b")
#: Verbs people use for the robot's behaviors, in their forms -> the robot's verb in the same
#: form. Poke is the thesis's own word for a push (its behaviors poke, push, pull, grasp).
SYNONYMS = {
    **{f"{v}{s}": f"push{t}" for v in ("shove", "nudge", "poke")
       for s, t in (("", ""), ("s", "es"), ("d", "ed"))},
    "drag": "pull", "drags": "pulls", "dragged": "pulled",
    "lift": "grasp", "lifts": "grasp", "lifted": "grasped",
    "grip": "grasp", "grips": "grasp", "gripped": "grasped",
}  # fmt: skip
#: The words a misspelling may be read as: every word the grammar knows, and the synonyms,
#: of three letters or more (as a word of two letters is not read as a misspelling, no
#: misspelling is read as one: "eat" is not "at").
TARGETS = tuple(sorted(w for w in KNOWN | set(SYNONYMS) if len(w) > 2))
#: What an unknown word is named back with: the content words (not the small ones).
CONTENT = tuple(
    sorted(set(NOUNS) | set(PLURALS) | set(ADJECTIVES) | set(GRADED) | set(DIRECTIONS)
           | {"push", "pull", "grasp", "grab", "move", "knock", "topple", "pick", "object"})
)  # fmt: skip


def max_edits(word: str) -> int:
    """How far a misspelling may be from its word: one edit up to five letters, two beyond;
    none for words of two letters or fewer (too many words are one edit from them)."""
    if len(word) <= 2:
        return 0
    return 1 if len(word) <= 5 else 2


def corrections(word: str) -> list[str]:
    """The known words ``word`` may be a misspelling of, likeliest first: those nearest it
    within ``max_edits``, the ones with its first letter, then the longest shared start,
    before the others (the parse picks the first that makes a sentence)."""
    limit = max_edits(word)
    if not limit:
        return []
    found = process.extract(word, TARGETS, scorer=OSA.distance, score_cutoff=limit, limit=None)
    if not found:
        return []
    best = min(score for _, score, _ in found)

    nearest = [w for w, score, _ in found if score == best]
    shared = {w: len(os.path.commonprefix([w, word])) for w in nearest}
    return sorted(nearest, key=lambda w: (w[0] != word[0], -shared[w], w in PLURALS, w))


def nearest_known(word: str, count: int = 2) -> list[str]:
    """The content words nearest ``word`` (what an unknown-word answer offers instead)."""
    found = process.extract(word, CONTENT, scorer=OSA.distance, limit=count)
    return [w for w, _, _ in found]


@dataclasses.dataclass(frozen=True)
class Reading:
    """The text as it will be parsed, and what was read otherwise than typed (a misspelling
    -> the word it was read as)."""

    text: str
    corrected: dict[str, str]


MAX_READINGS = 8  # the misspelt sentences tried, at most


def readings(text: str) -> list[Reading]:
    """``text`` normalised, fillers dropped, synonyms read as the robot's verbs, and each
    misspelt word as one of its ``corrections``: every such reading, likeliest first (at
    most ``MAX_READINGS``). A word with no correction stays as typed (the grammar names it)."""
    done: list[tuple[list[str], dict[str, str]]] = [([], {})]
    for word in PHRASES.sub(" ", normalise(text)).split():
        if word in FILLERS:
            continue
        options = [(SYNONYMS.get(word, word), None)]
        if word not in KNOWN and not word.isdigit() and word not in SYNONYMS:
            options = [(SYNONYMS.get(w, w), w) for w in corrections(word)] or options
        done = [
            (words + [w], {**fixed, word: typo} if typo else fixed)
            for words, fixed in done
            for w, typo in options
        ][:MAX_READINGS]
    return [Reading(" ".join(words), fixed) for words, fixed in done]
