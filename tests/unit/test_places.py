"""References by place (issue 43): the grammar's place phrases -> ``Ref`` fields, and the
resolver picking the object from where perception sees each one (``Seen.at``), never from
the simulator's pose; over a fake robot (``language_fakes``)."""

from __future__ import annotations

import numpy as np
import pytest

from bus_schema.language import Ref
from services.language import grammar
from services.language.answer import Answerer, Seen
from services.language.meaning import ref_words
from tests.unit.language_fakes import FakeRobot, ask


def _seen(id_, at, noun="box", pose=None):
    """An object perception sees at ``at``; its simulator pose (``position``) elsewhere,
    so a pick made from the pose would show."""
    return Seen(id_, pose or (0.0, 0.0), np.array([0.0]), (noun, 0.9), {}, at=at)


def row():
    """Left to right in the robot's frame (y grows to its right): a ball, a box, a cup;
    the cup nearer the robot (x nearer 0), the box farther."""
    return [
        _seen(1, (-0.30, -0.15), "ball"),
        _seen(2, (-0.40, 0.00), "box"),
        _seen(3, (-0.25, 0.15), "cup"),
        Seen(4, (-0.3, 0.3), None, ("box", 0.8)),  # on the table, not seen: has no place
    ]


@pytest.mark.parametrize(
    ("text", "ref"),
    [
        ("push the left one forward", Ref(place="left")),
        ("what is the rightmost box", Ref(noun="box", place="right")),
        ("grasp the object on my left", Ref(place="right")),  # the person faces the robot
        ("pull the one nearest to you", Ref(place="nearest")),
        ("pull the box nearest to me", Ref(noun="box", place="farthest")),
        ("what is the one in the middle", Ref(place="middle")),
        ("push the ball next to the box", Ref(noun="ball", near=Ref(noun="box"))),
        ("push the ball that is beside the cup", Ref(noun="ball", near=Ref(noun="cup"))),
        ("push the box behind the ball", Ref(noun="box", place="farthest", of=Ref(noun="ball"))),
        ("pull the one in front of object 2", Ref(place="nearest", of=Ref(number=2))),
        ("grasp the one to the left of the cup", Ref(place="left", of=Ref(noun="cup"))),
        ("what is between object 1 and object 3", Ref(between=(Ref(number=1), Ref(number=3)))),
    ],
)
def test_place_phrases_parse_into_the_reference_in_the_robots_frame(text, ref):
    (meaning,) = grammar.parse(text)
    assert meaning.ref == ref


def test_a_push_said_on_my_left_stays_a_direction():
    (meaning,) = grammar.parse("push the ball on my left please")
    assert meaning.ref == Ref(noun="ball") and meaning.behavior == "push-right"


@pytest.mark.parametrize(
    ("text", "picked"),
    [
        ("what is the left one", 1),
        ("what is the object on my left", 3),  # the person's left: the robot's right
        ("what is the nearest one", 3),
        ("what is the farthest one", 2),
        ("what is the one in the middle", 2),
        ("what is the object next to the ball", 2),
        ("what is the one to the right of the ball", 2),  # the nearest of those right of it
        ("what is behind the cup", 2),
        ("what is in front of object 2", 1),  # of the two nearer me, the nearer it
        ("what is between the ball and the cup", 2),
        ("what is the rightmost box", 2),  # object 4, a box further right, is not seen
    ],
)
def test_a_place_picks_the_object_where_perception_sees_it(text, picked):
    answerer = Answerer(FakeRobot())
    answer, status, _ = ask(answerer, text, row)
    assert status == "ok", answer
    assert answer.startswith(f"Object {picked} is"), answer
    assert answerer.it == picked  # "it" is now the object picked


def test_nothing_there_is_refused_and_a_near_tie_is_asked_back():
    answerer = Answerer(FakeRobot())
    answer, status, _ = ask(answerer, "what is to the left of the ball", row)
    assert status == "refused" and "nothing to the left of object 1" in answer
    twins = [_seen(1, (-0.30, -0.10)), _seen(2, (-0.31, -0.09)), _seen(3, (-0.3, 0.2))]
    answer, status, _ = ask(answerer, "pull the left box", lambda: twins)
    assert status == "ambiguous" and "object 1 or object 2" in answer
    assert answerer.robot.done == []
    answer, status, _ = ask(answerer, "number 2", lambda: twins)  # the reply names one
    assert status == "ok" and answerer.robot.done == [("pull", 2)], answer


def test_an_object_not_seen_has_no_place_and_an_anchor_not_seen_is_said():
    answerer = Answerer(FakeRobot())
    answer, status, _ = ask(answerer, "what is the object next to object 4", row)
    assert status == "refused" and "cannot see object 4" in answer
    unseen = [Seen(1, (-0.3, 0.0), None, ("box", 0.8)), Seen(2, (-0.3, 0.2), None)]
    answer, status, _ = ask(answerer, "what is the left one", lambda: unseen)
    assert status == "refused" and "cannot see" in answer


def test_a_place_is_said_back_in_words():
    (meaning,) = grammar.parse("push the box behind the ball")
    assert ref_words(meaning.ref) == "the box behind the ball"
    (meaning,) = grammar.parse("what is between object 1 and the cup")
    assert ref_words(meaning.ref) == "the one between object 1 and the cup"
    assert ref_words(Ref(place="nearest")) == "the one nearest to me"


def test_a_long_or_deeply_nested_sentence_is_refused_quickly_by_name():
    nested = "push the ball " + "next to the ball " * 290 + "left"  # 1,164 words
    with pytest.raises(grammar.NotUnderstood, match=f"more than {grammar.MAX_WORDS} words"):
        grammar.parse(nested)
    (meaning,) = grammar.parse("push the ball " + "next to the ball " * 10 + "left")
    assert meaning.ref.near.near.near is not None  # ten deep, within the bound
    with pytest.raises(grammar.UnknownWords):  # unknown words are still named first
        grammar.parse("flurb " * 100)


def test_a_reply_to_a_question_about_an_anchor_fills_the_anchor():
    """ "Pull the ball next to the box" with two boxes asks which box; "object 2" then names
    the box, not the object to pull."""
    scene = [_seen(1, (-0.30, -0.20), "ball"), _seen(2, (-0.30, -0.10), "box"),
             _seen(3, (-0.30, 0.10), "box"), _seen(4, (-0.30, 0.20), "ball")]  # fmt: skip
    robot = FakeRobot()
    answerer = Answerer(robot)
    answer, status, _ = ask(answerer, "pull the ball next to the box", lambda: scene)
    assert status == "ambiguous" and "Which box" in answer and robot.done == []
    answer, status, _ = ask(answerer, "object 3", lambda: scene)
    assert status == "ok" and robot.done == [("pull", 4)], answer  # the ball beside box 3
    answer, status, _ = ask(answerer, "push object 1 left with the box", lambda: scene)
    assert status == "ambiguous", answer  # which box to push with
    ask(answerer, "object 2", lambda: scene)
    assert robot.done[-1] == ("tool-push-left", 1, 2)
