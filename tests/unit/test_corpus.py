"""The language corpus (issue 43): frozen, split by its seed, labelled in the contract's
terms (or the corpus's named proposals), and scored as labelled."""

from __future__ import annotations

import msgspec
import pytest

from bus_schema.language import Meaning, Ref
from bus_schema.words import KINDS
from services.language import corpus
from services.language.grammar import parse

BOOK = corpus.load()
SECOND = corpus.load(corpus.SETS[2])


def test_the_corpus_is_large_and_each_sentence_is_there_once():
    texts = [s.text for s in BOOK.sentences]
    assert len(texts) >= 300
    again = [s.text for s in SECOND.sentences]
    assert len(again) >= 200 and len(set(again)) == len(again)
    assert not set(texts) & set(again)  # the second set is new sentences
    assert len(set(texts)) == len(texts)
    families = {s.family for s in BOOK.sentences}
    assert len(families) >= 10
    for family in families:
        halves = {s.half for s in BOOK.sentences if s.family == family}
        assert halves == {"dev", "held_out"}, family


@pytest.mark.parametrize("book", [BOOK, SECOND], ids=["set1", "set2"])
def test_the_split_is_the_one_its_seed_makes(book):
    assert [s.half for s in book.sentences] == corpus.halves(book.sentences, book.split_seed)
    moved = corpus.halves(book.sentences, book.split_seed + 1)
    assert moved != [s.half for s in book.sentences]  # the check can fail
    for family in {s.family for s in book.sentences}:
        assert {s.half for s in book.sentences if s.family == family} == {"dev", "held_out"}


def _refs(clause: dict):
    for key in ("ref", "other", "tool"):
        if key in clause:
            yield clause[key]


def _ref_fields(ref: dict):
    yield from ref
    for key in ("of", "near"):
        if key in ref:
            yield from _ref_fields(ref[key])
    for inner in ref.get("between", ()):
        yield from _ref_fields(inner)


@pytest.mark.parametrize("book", [BOOK, SECOND], ids=["set1", "set2"])
def test_every_label_is_the_contracts_or_a_named_proposal(book):
    kinds = set(KINDS) | set(book.proposed.kinds)
    fields = set(Meaning.__struct_fields__) | set(book.proposed.meaning_fields)
    ref_fields = set(Ref.__struct_fields__) | set(book.proposed.ref_fields)
    for s in book.sentences:
        assert bool(s.expect.clauses) != (s.expect.refuse is not None), s.text
        for clause in s.expect.clauses:
            assert clause["kind"] in kinds, s.text
            assert set(clause) <= fields, s.text
            for ref in _refs(clause):
                assert set(_ref_fields(ref)) <= ref_fields, s.text
            if (
                clause["kind"] in KINDS
                and set(clause) <= set(Meaning.__struct_fields__)
                and all(set(_ref_fields(r)) <= set(Ref.__struct_fields__) for r in _refs(clause))
            ):
                msgspec.convert(clause, Meaning)  # the contract takes it: the words on its lists


def _gives(*clauses):
    return lambda _text: list(clauses)


def _raises(exc):
    def parse(_text):
        raise exc

    return parse


@pytest.mark.parametrize(
    ("text", "parse", "outcome"),
    [
        ("push the ball left", parse, "right"),  # the grammar gives the label
        ("push the ball left", _gives(Meaning(kind="act", behavior="push-left")), "wrong_meaning"),
        ("push the ball left", _raises(corpus.UnknownWords(["push"])), "missed"),
        ("asdf qwerty", parse, "refused_right"),
        ("asdf qwerty", _raises(corpus.NotUnderstood("no")), "refused_wrong"),
        ("asdf qwerty", _gives(Meaning(kind="odd_one_out")), "accepted"),
        ("grasp the ball with the cylinder", parse, "refused_right"),  # parsed: the answer refuses
    ],
)
def test_a_parse_is_scored_against_the_labels(text, parse, outcome):
    sentence = next(s for s in BOOK.sentences if s.text == text)
    assert corpus.score(sentence, parse).outcome == outcome


def test_a_parser_that_gives_every_label_scores_everything_right():
    """Every sentence of the corpus, its label said in the contract (a parser that gives
    each label scores each sentence right)."""
    by_text = {s.text: s for s in BOOK.sentences}

    def oracle(text):
        s = by_text[text]
        if s.expect.refuse == "not_understood":
            raise corpus.NotUnderstood(s.expect.why)
        if s.expect.refuse == "unknown_words":
            raise corpus.UnknownWords(s.expect.unknown)
        return [corpus.meaning_of(label) for label in s.expect.clauses] or [Meaning(kind="act")]

    sayable = [s for s in BOOK.sentences if all(corpus.meaning_of(c) for c in s.expect.clauses)]
    assert len(sayable) == len(BOOK.sentences)  # every proposal is in the contract now
    scored = [corpus.score(s, oracle) for s in sayable]
    assert all(s.ok for s in scored)
    counts = corpus.tally(scored)
    assert sum(counts[(h, "all")].total() for h in ("dev", "held_out")) == len(sayable)
