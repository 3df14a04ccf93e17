"""The conversation's state said back and the suggestions after a miss (issue 43, item 4):
each suggestion parses, a misspelt sentence comes back with the nearest known words, the
table's objects are named by a noun only one of them has."""

from __future__ import annotations

from bus_schema.language import Named
from services.language import grammar
from services.language.answer import Answerer
from services.language.suggest import ALWAYS, MOST, conversation, said_back, suggestions
from tests.unit.language_fakes import FakeRobot, ask

TABLE = [Named(id=1, noun="box", confidence=0.9), Named(id=2, noun="box", confidence=0.8),
         Named(id=3, noun="ball", confidence=0.9)]  # fmt: skip


def test_an_unknown_word_is_suggested_back_read_as_the_nearest_known_one():
    got = suggestions("pusj the ball left", {"pusj": ["push", "pull"]}, [])
    assert got[0] == "push the ball left"
    assert got[1:] == list(ALWAYS)


def test_suggestions_name_the_table_as_last_seen_and_all_parse():
    got = suggestions("", {}, [TABLE[2], TABLE[0], TABLE[1]])
    assert got == ["what is the ball?", "push the ball left", "what is object 1?",
                   "push object 1 left"]  # two boxes: by number  # fmt: skip
    for sentence in got + suggestions("blorp", {"blorp": ["ball"]}, TABLE):
        grammar.parse(sentence)  # raises if it does not
    assert len(suggestions("x", {"x": ["box"]}, TABLE)) <= MOST


def test_a_rewrite_that_does_not_parse_is_not_suggested():
    got = suggestions("purpel the", {"purpel": ["pull"]}, [])  # "pull the": no form
    assert got == list(ALWAYS)


def test_the_conversation_says_what_it_again_and_a_question_back_mean_now():
    answerer = Answerer(FakeRobot())
    assert conversation(answerer.it, answerer.last, answerer.pending).it == -1
    ask(answerer, "what is object 2")
    ask(answerer, "pull the box")  # two boxes: asked back
    now = conversation(answerer.it, answerer.last, answerer.pending)
    assert (now.it, now.last, now.waiting) == (2, "what is (object 2)", "pull the box")
    (meaning,) = grammar.parse("move object 1 left then forward")
    assert said_back(meaning) == "move object 1 left then forward"
