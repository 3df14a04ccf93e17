"""How a typed sentence is read before it is parsed (issue 43, item 3): fillers, synonyms,
misspellings within a small edit distance, and the nearest known words of an unknown one."""

from __future__ import annotations

import pytest

from services.language import grammar, spelling


@pytest.mark.parametrize(
    ("typed", "read_as"),
    [
        ("pussh", "push"),  # a letter too many
        ("teh", "the"),  # two letters swapped: one edit
        ("cilinder", "cylinder"),
        ("foward", "forward"),
        ("talest", "tallest"),
        ("cupp", "cup"),  # cup and cups are both one edit away: the singular first
    ],
)
def test_a_misspelling_is_read_as_the_nearest_known_word(typed, read_as):
    assert spelling.corrections(typed)[0] == read_as


@pytest.mark.parametrize("typed", ["small", "banana", "qwerty", "ab", "a" * 5000])
def test_a_word_too_far_from_every_known_word_is_not_corrected(typed):
    assert spelling.corrections(typed) == []  # "small" is two edits from "tall": too far


def test_fillers_go_synonyms_become_the_robots_verbs_and_typos_are_listed():
    (first, *_) = spelling.readings("Um, ok so shove the bal lefft!")
    assert first.text == "push the ball left"
    assert first.corrected == {"bal": "ball", "lefft": "left"}  # a synonym is no typo


def test_of_two_equally_near_words_the_one_that_parses_is_taken():
    assert spelling.corrections("wich")[:2] in (["which", "with"], ["with", "which"])
    (meaning,), reading = grammar.understand("wich is the tallest")
    assert meaning == grammar.Meaning("which_most", adjective="tall")
    assert reading.corrected == {"wich": "which"}


def test_the_readings_are_bounded():
    many = " ".join(["wich"] * 12)  # two readings per word: 4,096 sentences, not tried
    assert len(spelling.readings(many)) == spelling.MAX_READINGS


def test_an_unknown_word_stays_unknown_and_its_nearest_known_words_are_named():
    with pytest.raises(grammar.UnknownWords) as exc:
        grammar.parse("push the banana left")
    assert exc.value.words == ["banana"]
    near = spelling.nearest_known("purple", count=2)
    assert len(near) == 2 and set(near) <= set(spelling.CONTENT)
