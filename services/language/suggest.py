"""The conversation's state said back, and what to say after a miss (issue 43, item 4;
bus-free): what "it", "do that again" and a reply to a question back mean now; and, after a
sentence not understood or refused, a few sentences the robot would understand: the
sentence with each unknown word read as the nearest word it knows (when that parses), then
questions and commands about the objects on the table as it was last seen. Every
suggestion parses; none claims anything about the table (they are sentences to try)."""

from __future__ import annotations

import itertools

from bus_schema.language import Conversation, Named
from services.language import grammar
from services.language.lexicon import normalise
from services.language.meaning import Meaning, ref_words
from services.language.terms import EFFECT_WORDS, doing

MOST = 4  # suggestions at most
#: what to try whatever the table holds
ALWAYS = ("what do you see?", "which objects can you knock over?")


def said_back(meaning: Meaning) -> str:
    """A clause in a few words: "push object 2 left", "move it left then forward", "what
    is (the box)"."""
    what = ref_words(meaning.ref) if meaning.ref is not None else ""
    if meaning.kind == "act" and meaning.behavior:
        return doing(meaning.behavior, what or "it")
    if meaning.kind == "move":
        return f"move {what or 'it'} {' then '.join(meaning.directions)}"
    if meaning.kind == "effect":
        return f"make {what or 'it'} {EFFECT_WORDS.get(meaning.effect, meaning.effect)}"
    kind = meaning.kind.replace("_", " ")
    return f"{kind} ({what})" if what else kind


def conversation(it: int | None, last: Meaning | None, pending: list[Meaning]) -> Conversation:
    return Conversation(
        it=-1 if it is None else it,
        last="" if last is None else said_back(last),
        waiting=said_back(pending[0]) if pending else "",
    )


def parses(text: str) -> bool:
    try:
        grammar.parse(text)
    except (grammar.NotUnderstood, grammar.UnknownWords):
        return False
    return True


def suggestions(text: str, nearest: dict[str, list[str]], table: list[Named]) -> list[str]:
    """Up to ``MOST`` sentences to try instead of ``text``: it with each unknown word read
    as one of its nearest known words (``nearest``), then sentences about ``table`` (the objects as
    last seen: a noun only one of them has names it, else its number), then ``ALWAYS``."""
    out = []
    if nearest:  # each unknown word as each of its nearest (the first two), in turn
        words = normalise(text).split()
        options = [nearest.get(w, [])[:2] or [w] for w in words]
        out += [" ".join(choice) for choice in itertools.islice(itertools.product(*options), 8)]
    nouns = [n.noun for n in table]
    for named in table[:2]:
        ref = f"the {named.noun}" if named.noun and nouns.count(named.noun) == 1 else (
            f"object {named.id}")  # fmt: skip
        out += [f"what is {ref}?", f"push {ref} left"]
    out += ALWAYS
    kept: list[str] = []
    for sentence in out:
        if sentence not in kept and parses(sentence):
            kept.append(sentence)
    return kept[:MOST]
