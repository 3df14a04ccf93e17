"""The robot's memory of what it did (issue 43): what it did, to which object, with what
effect, why, and undoing the last move; over a fake robot (``language_fakes``) whose table
moves as told, so an undo has somewhere to move back from."""

from __future__ import annotations

import numpy as np
import pytest

from bus_schema.language import Ref
from services.language import grammar
from services.language.answer import Answerer, Seen
from tests.unit.language_fakes import FakeRobot


class MovingTable:
    """Two objects perception sees; a push-left moves object 1 10 cm to the robot's left,
    a push by object 2 knocks it over; ``move`` puts an object where it is sent."""

    def __init__(self):
        self.at = {1: (-0.30, -0.05), 2: (-0.30, 0.10)}
        self.robot = FakeRobot()
        self.robot.do = self.do
        self.robot.move = self.move

    def do(self, behavior, object_id):
        self.robot.done.append((behavior, object_id))
        if object_id == 2:
            return "knocked"
        if behavior == "push-left":
            x, y = self.at[object_id]
            self.at[object_id] = (x, y - 0.10)
            return "moved-left"
        return "no-change"

    def move(self, object_id, dx, dy, tool_id=0):
        self.robot.moves.append((object_id, round(dx, 3), round(dy, 3)))
        x, y = self.at[object_id]
        self.at[object_id] = (x + dx, y + dy)
        return True, ["push-right"], ""

    def scene(self):
        tall = {1: 0.0, 2: 1.0}
        return [
            Seen(
                i,
                (0.0, 0.0),
                np.array([tall[i]]),
                ("ball" if i == 1 else "box", 0.9),
                {},
                at=self.at[i],
            )  # fmt: skip
            for i in (1, 2)
        ]


def _ask(answerer, table, text):
    meanings, reading = grammar.understand(text)
    return answerer.ask(meanings, table.scene, reading.text)


@pytest.mark.parametrize(
    ("text", "kind", "ref", "behavior"),
    [
        ("what did you just do", "history", None, ""),
        ("what did you do to the ball", "history", Ref(noun="ball"), ""),
        ("which objects did you push", "history", None, "push"),
        ("did you pull object 2?", "history", Ref(number=2), "pull"),
        ("where did the ball go?", "history", Ref(noun="ball"), ""),
        ("why did you push the box left?", "why", Ref(noun="box"), "push-left"),
        ("undo that", "undo", None, ""),
        ("take that back", "undo", None, ""),
    ],
)
def test_questions_about_its_own_past_parse(text, kind, ref, behavior):
    (meaning,) = grammar.parse(text)
    assert (meaning.kind, meaning.ref, meaning.behavior) == (kind, ref, behavior)


def test_before_anything_is_done_it_says_so_and_undoes_nothing():
    table = MovingTable()
    answerer = Answerer(table.robot)
    answer, status, _ = _ask(answerer, table, "what did you do?")
    assert status == "ok" and answer.startswith("I have not done anything yet"), answer
    answer, status, _ = _ask(answerer, table, "undo that")
    assert status == "refused" and table.robot.moves == [], answer


def test_what_it_did_to_what_with_what_effect_and_why_from_its_own_deeds():
    table = MovingTable()
    answerer = Answerer(table.robot)
    _ask(answerer, table, "push the ball left")
    _ask(answerer, table, "pull object 2")
    answer, _, _ = _ask(answerer, table, "what did you just do")
    assert answer == "Last, I did pull (it fell over) on object 2, when you said 'pull object 2'."
    answer, _, _ = _ask(answerer, table, "what did you do to the ball")
    assert answer.startswith("To object 1 I did push-left (it moved left)."), answer
    assert "10 cm to my left of where it was before" in answer  # where perception sees it
    answer, _, _ = _ask(answerer, table, "which objects did you push")
    assert answer.startswith("The objects I pushed: object 1 (push-left"), answer
    answer, _, _ = _ask(answerer, table, "did you pull object 1?")
    assert answer.startswith("No: I have not done pull on object 1"), answer
    answer, _, _ = _ask(answerer, table, "did you pull object 2?")
    assert answer.startswith("Yes: I did pull (it fell over) on object 2"), answer
    answer, _, _ = _ask(answerer, table, "why did you push the ball left?")
    assert answer == "To push object 1 left: you asked me to, saying 'push the ball left'."
    answer, _, _ = _ask(answerer, table, "why did you pull the ball?")
    assert answer == "I have not done pull on object 1."


def test_the_record_alone_is_answered_without_a_look_at_the_table():
    """A question of the record alone ("what did you do?") takes no snapshot; one naming
    an object ("what did you do to the ball?") and an undo look (which one, where it is)."""
    table = MovingTable()
    answerer = Answerer(table.robot)
    _ask(answerer, table, "push the ball left")
    looks = []

    def counted():
        looks.append(1)
        return table.scene()

    for text, looked in (("what did you just do", 0), ("which objects did you push", 0),
                         ("why did you push the ball left", 1), ("what did you do to the ball", 1),
                         ("undo that", 2)):  # fmt: skip
        meanings, reading = grammar.understand(text)
        answer, status, _ = answerer.ask(meanings, counted, reading.text)
        assert status == "ok" and len(looks) == looked, (text, answer, len(looks))
        looks.clear()


def test_undo_moves_the_object_back_where_it_was_seen_and_a_fall_is_not_undone():
    table = MovingTable()
    answerer = Answerer(table.robot)
    _ask(answerer, table, "push the ball left")
    answer, status, _ = _ask(answerer, table, "undo that")
    assert status == "ok" and answer.startswith("I moved object 1 back where it was"), answer
    assert table.robot.moves == [(1, 0.0, 0.1)]  # 10 cm back to the robot's right
    assert table.at[1] == pytest.approx((-0.30, -0.05))
    _ask(answerer, table, "push object 2 left")  # knocks it over
    answer, status, _ = _ask(answerer, table, "undo that")
    assert status == "refused" and "it fell over" in answer
    assert len(table.robot.moves) == 1  # nothing moved for it


def test_undo_takes_back_the_whole_last_command():
    table = MovingTable()
    answerer = Answerer(table.robot)
    _ask(answerer, table, "push the ball left twice")  # 20 cm left, in two deeds
    answer, status, _ = _ask(answerer, table, "undo that")
    assert status == "ok" and table.robot.moves == [(1, 0.0, 0.2)], answer
