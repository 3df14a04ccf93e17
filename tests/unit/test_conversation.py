"""The language's conversation beyond the thesis's questions (issue 43): cancelling, greeting,
describing an object, what the robot can do, counts, the last clause again, a reply to a
question back; over a fake robot and a fixed table (``language_fakes``)."""

from __future__ import annotations

import pytest

from services.language import grammar
from services.language.answer import Answerer, Refusal
from tests.unit.language_fakes import FakeRobot, ask


def _unseeable():
    raise Refusal("nothing learned yet")


@pytest.mark.parametrize(
    ("text", "said"),
    [
        ("don't push the ball", "All right: I will not push the ball."),
        ("do not push object 2 left", "All right: I will not push object 2 left."),
        (
            "please don't knock over the tall box",
            "All right: I will not make the tall box fall over.",
        ),
        ("leave the cup alone", "All right: I will leave the cup alone."),
        ("stop", "All right: I will not move anything."),
        ("never mind", "All right: I will not move anything."),
        ("hello", "Hello! Ask me about the objects"),
        ("thank you", "You are welcome."),
    ],
)
def test_a_cancellation_or_a_greeting_is_acknowledged_without_the_table_and_nothing_moves(
    text, said
):
    robot = FakeRobot()
    (meaning,), reading = grammar.understand(text)
    answer, status, clauses = Answerer(robot).ask([meaning], _unseeable, reading.text)
    assert status == "ok" and answer.startswith(said), answer  # the table was not needed
    assert robot.done == [] and robot.moves == []


def test_a_cancellation_beside_a_question_still_looks_at_the_table():
    robot = FakeRobot()
    answer, status, _ = ask(Answerer(robot), "don't push it then what is object 1")
    assert status == "ok" and answer.endswith("(box 90 %, short 80 %)."), answer
    assert robot.done == []


def test_an_object_described_in_general_and_every_object_seen():
    robot = FakeRobot()
    answer, status, _ = ask(Answerer(robot), "tell me about object 2")
    assert status == "ok" and answer.startswith("Object 2 is a tall box"), answer
    assert "push left: fall over (90 %)" in answer and "pull: not change (86 %)" in answer
    answer, status, _ = ask(Answerer(robot), "what do you see?")
    assert status == "ok" and answer.startswith("I see 3 objects: object 1 (a short box)"), answer
    answer, status, _ = ask(Answerer(robot), "describe object 3")  # never seen: no guess
    assert (answer, status) == ("I cannot see object 3 from here.", "refused")
    assert robot.done == []


@pytest.mark.parametrize(
    ("text", "said"),
    [  # FakeRobot: a push knocks the tall object 2 over; nothing else changes anything
        ("which objects can you knock over?", "Most likely: object 2 (push left: fall over 90 %)."),
        ("can you push object 2 left?", "Probably not: if I push object 2 left, it will most "
         "likely fall over (90 %; move left 2 %)."),
        ("what can you pick up", "None of them, as far as I can tell: the likeliest is object 1"),
        ("what can you do with object 1?", "With object 1 I expect: grasp from the top: not "
         "change (86 %)"),
        ("what can you do", "I can push an object left, right or forward, pull it closer"),
    ],
)  # fmt: skip
def test_what_the_robot_can_do_is_answered_from_the_predictions(text, said):
    robot = FakeRobot()
    answer, status, _ = ask(Answerer(robot), text)
    assert status == "ok" and answer.startswith(said), answer
    assert robot.done == []  # a question about doing, nothing done
    if "which" in text or "pick up" in text:
        assert "I cannot see object 3 clearly" in answer  # left out, and said so


def test_a_command_done_twice_and_the_last_clause_again():
    robot = FakeRobot()
    answerer = Answerer(robot)
    answer, status, _ = ask(answerer, "push object 1 left twice")
    assert status == "ok" and robot.done == [("push-left", 1), ("push-left", 1)], answer
    assert answer == "I did push-left on object 1: nothing changed. Again: nothing changed."
    answer, status, clauses = ask(answerer, "do that again")
    assert status == "ok" and robot.done[-1] == ("push-left", 1) and len(robot.done) == 3
    assert clauses[0][0].kind == "again"  # the clause as said; the answer the act's
    ask(answerer, "what is object 1")
    answer, status, _ = ask(answerer, "what about object 2?")  # the last clause, of object 2
    assert status == "ok" and answer.startswith("Object 2 is a tall box"), answer
    assert len(robot.done) == 3  # a question again is no act


def test_again_with_nothing_before_is_refused_and_counts_are_bounded():
    answer, status, _ = ask(Answerer(FakeRobot()), "do it again")
    assert status == "refused" and "not done or been asked anything yet" in answer
    with pytest.raises(grammar.NotUnderstood, match="at most 5"):
        grammar.parse("push it left 9 times")


def test_a_reply_naming_one_object_completes_the_request_that_asked_back():
    robot = FakeRobot()
    answerer = Answerer(robot)
    answer, status, _ = ask(answerer, "push the box left and then pull it")
    assert status == "ambiguous" and robot.done == []  # two boxes: which one?
    answer, status, _ = ask(answerer, "the tall one")
    assert status == "ok" and robot.done == [("push-left", 2), ("pull", 2)], answer
    answer, status, _ = ask(answerer, "the tall one")  # nothing waits on it now
    assert status == "refused" and "I did not ask which one" in answer
    ask(answerer, "push the box left")
    ask(answerer, "what is object 1")  # another sentence: the question back is dropped
    answer, status, _ = ask(answerer, "object 2")
    assert status == "refused" and len(robot.done) == 2
