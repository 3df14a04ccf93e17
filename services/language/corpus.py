"""The frozen corpus of sentences a person might say to the robot (``tests/fixtures/
language_corpus.json``, issue 43), read as Structs, and a parser's outcome on each sentence
scored against its label.

A sentence is labelled with the clauses it should mean (each a ``Meaning``'s fields that
differ from their defaults; kinds and fields the grammar does not have yet are the
corpus's ``proposed``) or with the refusal it should get. The corpus was split once, per
family, into a development half (the grammar grows on it) and a held-out half (measured
only); the seed is in the file.
"""

from __future__ import annotations

import collections
import dataclasses
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, Literal

import msgspec
import numpy as np

from bus_schema.language import Meaning
from services.language.grammar import NotUnderstood, UnknownWords

FIXTURES = Path(__file__).resolve().parents[2] / "tests" / "fixtures"
PATH = FIXTURES / "language_corpus.json"
#: The sets: 1 (2026-12-24, the grammar grew on its development half), 2 (2026-12-25, written
#: after the first's held-out half had been read, to measure afresh; split by its own seed).
SETS = {1: PATH, 2: FIXTURES / "language_corpus_2.json"}
Half = Literal["dev", "held_out"]
Refusal = Literal["not_understood", "unknown_words", "refused"]


class Expect(msgspec.Struct, forbid_unknown_fields=True):
    """The clauses the sentence means, or the refusal it should get and why."""

    clauses: list[dict[str, Any]] = []
    refuse: Refusal | None = None
    why: str = ""
    unknown: list[str] = []


class Sentence(msgspec.Struct, forbid_unknown_fields=True):
    text: str
    family: str
    expect: Expect
    half: Half
    corrected: dict[str, str] = {}
    note: str = ""


class Proposed(msgspec.Struct, forbid_unknown_fields=True):
    """What the labels use that the contract does not have yet."""

    kinds: dict[str, str]
    meaning_fields: dict[str, str]
    ref_fields: dict[str, str]


class Corpus(msgspec.Struct, forbid_unknown_fields=True):
    corpus: str
    version: int
    frozen: str
    split_seed: int
    split: str
    readings: list[str]
    proposed: Proposed
    sentences: list[Sentence]


def load(path: Path = PATH) -> Corpus:
    """One set of the corpus (``SETS``), as frozen."""
    return msgspec.json.decode(path.read_bytes(), type=Corpus)


def halves(sentences: list[Sentence], seed: int) -> list[Half]:
    """The split the file was made with: each family's sentences (in file order) shuffled
    by ``numpy.random.default_rng(seed)`` (the families in sorted order, one generator),
    the first half of the shuffle (rounded up) dev, the rest held out."""
    rng = np.random.default_rng(seed)
    out: list[Half] = ["dev"] * len(sentences)
    for family in sorted({s.family for s in sentences}):
        idx = [i for i, s in enumerate(sentences) if s.family == family]
        for rank, j in enumerate(rng.permutation(len(idx))):
            out[idx[j]] = "dev" if rank < (len(idx) + 1) // 2 else "held_out"
    return out


def meaning_of(label: dict[str, Any]) -> Meaning | None:
    """A label as the contract's ``Meaning``; None when it uses a kind or field the
    contract does not have yet (a proposal: no parse can give it)."""
    try:
        return msgspec.convert(label, Meaning)
    except msgspec.ValidationError:
        return None


def said(value: Any) -> str:
    """A meaning (or a ref) in short: its fields that differ from their defaults."""
    if not isinstance(value, msgspec.Struct):
        return repr(value)
    parts = []
    for name in value.__struct_fields__:
        v = getattr(value, name)
        if v not in (None, "", (), [], False):
            inner = "(" + ", ".join(said(x) for x in v) + ")" if isinstance(v, tuple) else said(v)
            parts.append(f"{name}={inner}")
    return f"{type(value).__name__}({', '.join(parts)})"


Outcome = Literal["right", "wrong_meaning", "missed", "refused_right", "refused_wrong",
                  "accepted"]  # fmt: skip


@dataclasses.dataclass(frozen=True)
class Scored:
    """One sentence's outcome: ``right`` (the labelled clauses), ``wrong_meaning`` (other
    clauses), ``missed`` (refused, but it has a meaning), ``refused_right`` (the labelled
    refusal), ``refused_wrong`` (refused otherwise than labelled), ``accepted`` (a meaning
    where a refusal is labelled); ``got``: what the parser gave, in words."""

    sentence: Sentence
    outcome: Outcome
    got: str

    @property
    def ok(self) -> bool:
        return self.outcome in ("right", "refused_right")


def score(sentence: Sentence, parse: Callable[[str], list]) -> Scored:
    """``parse``'s outcome on ``sentence`` (the grammar's ``parse``: clauses, or it raises
    ``UnknownWords`` / ``NotUnderstood``). A label ``refused`` (parsed, then refused by the
    answer) is right here when the sentence parses: the refusal itself is the service's."""
    expect = sentence.expect
    try:
        got = list(parse(sentence.text))
    except UnknownWords as exc:
        refusal, words = "unknown_words", f"unknown words {exc.words}"
    except NotUnderstood:
        refusal, words = "not_understood", "not understood"
    else:
        text = "; ".join(said(m) for m in got)
        if expect.refuse == "refused":
            return Scored(sentence, "refused_right", text)
        if expect.refuse is not None:
            return Scored(sentence, "accepted", text)
        right = got == [meaning_of(label) for label in expect.clauses]
        return Scored(sentence, "right" if right else "wrong_meaning", text)
    if expect.refuse is None:
        return Scored(sentence, "missed", words)
    return Scored(sentence, "refused_right" if refusal == expect.refuse else "refused_wrong",
                  words)  # fmt: skip


def tally(scored: Iterable[Scored]) -> dict[tuple[str, str], collections.Counter]:
    """(half, family) -> outcome counts; (half, "all") too."""
    out: dict[tuple[str, str], collections.Counter] = collections.defaultdict(collections.Counter)
    for s in scored:
        for family in (s.sentence.family, "all"):
            out[(s.sentence.half, family)][s.outcome] += 1
    return out
