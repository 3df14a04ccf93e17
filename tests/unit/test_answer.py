"""The language service's answers (services/language/answer.py) over a fake robot and a
fixed table: no bus, no simulator, the real grammar."""

from __future__ import annotations

import numpy as np
import pytest

from bus_schema.sim import EFFECTS
from services.language import grammar
from services.language.answer import Answerer, Refusal, Seen
from tests.unit.language_fakes import FakeRobot, ask, table


def test_what_an_object_is_with_the_confidences():
    answer, status, _ = ask(Answerer(FakeRobot()), "what is object 1?")
    assert status == "ok"
    assert answer == "Object 1 is a short box (box 90 %, short 80 %)."


def test_unsure_words_are_hedged_by_the_stated_rule():
    def scene():
        return [
            Seen(1, (-0.3, -0.1), np.array([0.0]), ("box", 0.62), {"short-tall": ("short", 0.9)},
                 noun_alt=("ball", 0.30)),
            Seen(2, (-0.3, 0.1), np.array([0.0]), ("box", 0.45), {"short-tall": ("tall", 0.55)},
                 noun_alt=("ball", 0.40)),
            Seen(3, (-0.4, 0.0), None, ("cup", 0.9), {"short-tall": ("tall", 0.9)},
                 noun_alt=("box", 0.05), stale=True),
        ]  # fmt: skip

    answerer = Answerer(FakeRobot())
    answer, _, _ = ask(answerer, "what is object 1?", scene)
    assert answer == "Object 1 is probably a short box (box 62 %, short 90 %)."
    answer, _, _ = ask(answerer, "what is object 2?", scene)
    assert answer == (
        "Object 2 is a box or ball (box 45 %, ball 40 %: I cannot tell which; "
        "short or tall: I cannot tell (tall 55 %))."
    )
    answer, _, _ = ask(answerer, "what is object 3?", scene)
    assert answer.startswith("Object 3 is a tall cup (cup 90 %, tall 90 %). I cannot see it")
    answer, _, _ = ask(answerer, "is the cup tall?", scene)  # a reference by its old words
    assert answer.startswith("Yes: object 3 is tall (90 %). I cannot see it clearly now")
    answer, status, _ = ask(answerer, "what happens if i push object 3 left?", scene)
    assert status == "refused" and "cannot see object 3" in answer  # no guess from old views


def test_a_noun_asked_of_an_object_is_answered_yes_or_no_with_its_confidence():
    answerer = Answerer(FakeRobot())
    assert ask(answerer, "is object 1 a box?")[0] == "Yes: object 1 is a short box (box 90 %)."
    assert ask(answerer, "is object 1 a cup?")[0] == "No: object 1 is a short box (box 90 %)."


def test_which_objects_have_an_adjective():
    answer, status, _ = ask(Answerer(FakeRobot()), "which objects are tall?")
    assert status == "ok" and answer == "This is tall: object 2 (95 %)."


def test_an_ambiguous_reference_asks_back_and_stops_the_sentence():
    robot = FakeRobot()
    answer, status, clauses = ask(Answerer(robot), "push the box left and then pull it")
    assert status == "ambiguous" and answer.startswith("Which box do you mean")
    assert len(clauses) == 1 and robot.done == []  # nothing done on a guess


def test_it_is_the_last_object_named_and_the_table_is_looked_at_again_after_an_act():
    robot, looks = FakeRobot(), []

    def scene():
        looks.append(1)
        return table()

    answerer = Answerer(robot)
    answer, status, clauses = ask(answerer, "push the tall box left then pull it", scene)
    assert status == "ok", answer
    assert robot.done == [("push-left", 2), ("pull", 2)]
    assert "it fell over" in answer and len(looks) == 3


def test_what_a_behavior_would_do_is_the_predicted_effect():
    answer, _, _ = ask(Answerer(FakeRobot()), "what happens if I push object 2 left?")
    assert answer == "If I push-left object 2, it will most likely fall over (90 %)."


def test_how_to_make_an_effect_happen_names_the_best_behavior_or_a_plan():
    answer, _, _ = ask(Answerer(FakeRobot()), "how can I make object 2 fall over?")
    assert answer == (
        "To make object 2 fall over, push-left it (90 %); push-right (86 %), "
        "push-forward (86 %) might too."
    )
    robot = FakeRobot(plan=["push-left", "pull"])
    answer, _, _ = ask(Answerer(robot), "how can I make object 1 fall over?")
    assert "in steps: push-left then pull" in answer
    answer, _, _ = ask(Answerer(FakeRobot()), "how can I make object 1 fall over?")
    assert answer.startswith("Nothing I can do makes object 1 fall over")


def test_a_move_is_planned_in_steps_and_a_failure_says_why():
    robot = FakeRobot()
    answer, status, _ = ask(Answerer(robot), "move object 1 to the left")
    assert status == "ok" and robot.moves == [(1, 0.0, -0.20)]
    assert answer == "I moved object 1 left (push-left then push-left)."
    robot = FakeRobot(move=(False, ["push-left"], "the object is out of sight"))
    answer, _, _ = ask(Answerer(robot), "move object 1 to the left")
    assert answer == ("I tried to move object 1 left (push-left) but the object is out of sight.")
    answer, _, _ = ask(Answerer(FakeRobot(move=None)), "move object 1 to the left")
    assert answer == "I could not move object 1 left: the planner has no concepts yet."


def test_refusals_name_what_is_missing():
    answerer = Answerer(FakeRobot())
    answer, status, _ = ask(answerer, "what is object 3?")
    assert status == "refused" and answer == "I cannot see object 3 from here."
    answer, status, _ = ask(answerer, "what is object 9?")
    assert status == "refused" and "There is no object 9" in answer
    answer, status, _ = ask(Answerer(FakeRobot()), "push it left")
    assert status == "refused" and "what 'it' is" in answer


def test_a_table_that_cannot_be_named_is_a_refusal_not_a_failure():
    def scene():
        raise Refusal("I cannot ask icub/concept/rpc: no concepts learned yet")

    answer, status, clauses = ask(Answerer(FakeRobot()), "what is object 1?", scene)
    assert (status, clauses) == ("refused", []) and "no concepts learned yet" in answer


def test_the_tallest_and_the_shorter_one_are_graded_by_the_adjective_models():
    """Object 1 is short (80 %: tall 20 %), object 2 tall (95 %): the tallest box and the
    taller one are object 2, the shortest object 1; which is the tallest names it with the
    degrees; a near tie is asked back, an unlearned pair refused."""
    robot = FakeRobot()
    answer, status, _ = ask(Answerer(robot), "push the tallest box left")
    assert status == "ok" and robot.done == [("push-left", 2)], answer
    robot = FakeRobot()
    answer, _, _ = ask(Answerer(robot), "pull the shorter one")
    assert robot.done == [("pull", 1)], answer
    answer, status, _ = ask(Answerer(FakeRobot()), "which box is the tallest?")
    assert status == "ok"
    assert answer == "Object 2 (a tall box) is the tallest (tall 95 %; object 1: 20 %)."

    def tie():
        a = Seen(1, (-0.3, -0.1), np.array([0.0]), ("box", 0.9), {"short-tall": ("tall", 0.60)})
        b = Seen(2, (-0.3, 0.1), np.array([0.0]), ("box", 0.9), {"short-tall": ("tall", 0.61)})
        return [a, b]

    answer, status, _ = ask(Answerer(FakeRobot()), "grasp the tallest box", tie)
    assert status == "ambiguous" and "as tall as each other" in answer
    answer, status, _ = ask(Answerer(FakeRobot()), "which is the roundest")
    assert status == "refused" and answer == "I have not learned edgy-round yet."


def test_an_effect_as_a_command_is_brought_about_and_checked():
    """ "Knock over the tall box": the surest behavior (push-left, 90 %) is done and it fell
    over; for object 1 no behavior gives it, so the planner's steps are tried and the
    answer says it did not happen; no plan at all is said so, with nothing done."""
    robot = FakeRobot()
    answer, status, _ = ask(Answerer(robot), "knock over the tall box")
    assert status == "ok" and robot.done == [("push-left", 2)]
    assert answer == "I did push-left (it fell over) on object 2: done."
    robot = FakeRobot(plan=["push-left", "pull"])
    answer, _, _ = ask(Answerer(robot), "make object 1 fall over")
    assert robot.done == [("push-left", 1), ("pull", 1)]
    assert answer.endswith("on object 1, but it did not fall over."), answer
    robot = FakeRobot()
    answer, _, _ = ask(Answerer(robot), "please topple object 1")
    assert answer.startswith("Nothing I can do makes object 1 fall over") and robot.done == []


def test_the_odd_one_out_is_named_with_what_the_others_share():
    """Two short boxes and a tall box: the tall one stands out on its adjective and on
    every push (it falls over where the others do not change)."""
    scene = [
        Seen(1, (-0.3, -0.1), np.array([0.0]), ("box", 0.9), {"short-tall": ("short", 0.8)}),
        Seen(2, (-0.3, 0.1), np.array([1.0]), ("box", 0.7), {"short-tall": ("tall", 0.95)}),
        Seen(4, (-0.4, 0.0), np.array([0.0]), ("box", 0.8), {"short-tall": ("short", 0.7)}),
    ]
    answer, status, clauses = ask(
        Answerer(FakeRobot()), "Which one is the odd one out?", lambda: scene
    )
    assert status == "ok" and clauses[0][0].kind == "odd_one_out"
    assert answer == (
        "Object 2 (a tall box) is the odd one out: the others are short and would not change "
        "if I push-left or push-right them; it is tall and would fall over if I push-left or "
        "push-right it."
    )
    robot = FakeRobot()  # "it" is then the odd one just named
    answerer = Answerer(robot)
    ask(answerer, "what is the odd one out", lambda: scene)
    ask(answerer, "push it left", lambda: scene)
    assert robot.done == [("push-left", 2)]


def test_no_odd_one_out_among_alike_objects_or_too_few():
    alike = [Seen(k, (-0.3, 0.1 * k), np.array([0.0]), ("box", 0.9),
                  {"short-tall": ("short", 0.8)}) for k in (1, 2, 3)]  # fmt: skip
    answer, status, _ = ask(Answerer(FakeRobot()), "which doesn't belong?", lambda: alike)
    assert status == "ok" and answer.startswith("None of them is the odd one out")
    answer, status, _ = ask(Answerer(FakeRobot()), "what's the odd one out", table)
    assert status == "refused" and "three objects or more" in answer and "I see 2" in answer


def test_odd_one_out_scores_and_ties():
    from services.language.odd import Attribute, odd_one_out

    def obj(noun, adjective):
        return [Attribute("noun", "noun", noun), Attribute("edgy-round", "adjective", adjective)]

    verdict = odd_one_out([obj("box", "edgy"), obj("ball", "round"), obj("box", "edgy")])
    assert verdict.odd == 1 and verdict.scores == [0.0, 3.0, 0.0]
    assert [a.key for a, _ in verdict.reasons[1]] == ["noun", "edgy-round"]  # noun first
    tie = odd_one_out([obj("box", "edgy"), obj("ball", "edgy"), obj("box", "round")])
    assert tie.odd == 1  # the noun outweighs the adjective
    lone = odd_one_out([obj("box", "edgy"), obj("ball", "round"), obj("cup", "edgy")])
    assert lone.odd == 1 and lone.scores == [0.0, 1.0, 0.0]  # all nouns differ: round
    mixed = [obj("box", "edgy"), obj("ball", "round"), obj("cup", "edgy"), obj("cup", "round")]
    assert odd_one_out(mixed).odd is None  # the others never all agree
    two = odd_one_out([obj("box", "edgy"), obj("box", "round"), obj("box", "round"),
                       obj("box", "edgy")])  # fmt: skip
    assert two.odd is None and two.scores == [0.0] * 4
    with pytest.raises(ValueError, match="3 objects or more"):
        odd_one_out([obj("box", "edgy")] * 2)


class ComparingRobot(FakeRobot):
    """Knows which of two objects is taller: the one of the larger first feature."""

    def compare(self, a, b, adjective):
        taller = 0.9 if a[0] > b[0] else 0.1
        return {"AS": taller if adjective == "tall" else 1.0 - taller, "P": 0.5}


def test_is_one_object_taller_than_another():
    answerer = Answerer(ComparingRobot())
    answer, status, clauses = ask(answerer, "is object 2 taller than object 1?")
    assert (answer, status) == ("Yes: object 2 is taller than object 1 (90 %).", "ok")
    assert clauses[0][0].kind == "compare"
    assert ask(answerer, "is object 1 taller than object 2?")[0] == (
        "No: object 1 is shorter than object 2 (90 %)."
    )
    answer, _, _ = ask(answerer, "what is object 1 then is object 2 shorter than it")
    assert answer.endswith("No: object 2 is taller than object 1 (90 %).")  # it: object 1
    assert ask(answerer, "is object 1 taller than object 1")[1] == "refused"
    answer, status, _ = ask(answerer, "is object 3 taller than object 1")
    assert status == "refused" and "cannot see object 3" in answer
    with pytest.raises(grammar.NotUnderstood, match="taller than"):
        grammar.parse("is object 1 tallest than object 2")


class MovingRobot(FakeRobot):
    """Pushes move object 1 (the short one) left; its moves slide a short way, smoothly;
    no adverb was learned for the pull."""

    def __init__(self):
        super().__init__()
        self.asked: list[str] = []

    def effects(self, features):
        out = super().effects(features)
        if features[0] <= 0.5:
            p = np.full(len(EFFECTS), 0.02)
            p[EFFECTS.index("moved-left")] = 0.86
            out["push-left"] = p
        return out

    def adverbs(self, features, behavior):
        self.asked.append(behavior)
        if behavior == "pull":
            return {}
        return {"near-far": ("near", 0.7), "sliding-rolling": ("sliding", 0.95),
                "smoothly-jerkily": ("smoothly", 0.9)}  # fmt: skip


def test_how_a_push_would_move_an_object_in_adverbs():
    robot = MovingRobot()
    answerer = Answerer(robot)
    answer, status, clauses = ask(answerer, "how will object 1 move if i push it left?")
    assert status == "ok" and clauses[0][0].kind == "how_moves"
    assert answer == (
        "If I push object 1 left, it will most likely move left (86 %), sliding a short way, "
        "smoothly (sliding 95 %, near 70 %, smoothly 90 %)."
    )
    answer, _, _ = ask(answerer, "how would object 2 move if i pushed it right")
    assert answer == (
        "If I push object 2 right, it will most likely fall over (86 %); if it moves at all: "
        "sliding a short way, smoothly (sliding 95 %, near 70 %, smoothly 90 %)."
    )  # the likeliest effect is no move: the adverbs are of a move if there is one
    answer, _, _ = ask(answerer, "how does it move if i push it")
    assert answer.count("If I push object 2") == 3  # every push, of "it" (object 2)
    answer, status, _ = ask(answerer, "how will object 1 move if i pull it")
    assert status == "refused" and "not learned how a pull moves" in answer
    robot.asked.clear()
    answer, status, _ = ask(answerer, "how will object 1 move if i grasp it")
    assert status == "refused" and "grasps lift them" in answer
    assert robot.asked == []  # nothing asked of the concepts for a grasp
    answer, status, _ = ask(answerer, "how will object 3 move if i push it left")
    assert status == "refused" and "cannot see object 3" in answer


def test_pushing_with_another_object_as_a_tool():
    robot = FakeRobot()
    answerer = Answerer(robot)
    answer, status, _ = ask(answerer, "push object 1 left with the tall box")
    assert status == "ok" and answer == "I pushed object 1 left with object 2: it moved left."
    assert robot.done == [("tool-push-left", 1, 2)]
    # no direction: the tool push likeliest to move it its own way (right, 80 %)
    answer, _, _ = ask(answerer, "push it with object 2")
    assert answer == "I pushed object 1 right with object 2: it moved right."
    answer, _, _ = ask(answerer, "what happens if i push object 1 forward with object 2")
    assert answer == (
        "If I push object 1 forward with object 2, it will most likely not change (90 %)."
    )
    answer, _, _ = ask(answerer, "move object 1 left using object 2")
    assert robot.moves[-1] == (1, 0.0, -0.2, 2) and answer.startswith("I moved object 1 left")


def test_pulling_with_what_perception_sees_as_a_hook():
    """ "the hook" is the object whose perceived box looks like one (no learned noun); a pull
    with what looks straight, or a push with the hook, is refused saying why."""
    from core.features import LAYOUT, SIZE

    def box(dims, x, y):
        v = np.zeros(SIZE)
        for name, value in zip(("pos_x", "pos_y", "dim_x", "dim_y", "dim_z", "presence"),
                               (x, y, *dims, 1.0), strict=True):  # fmt: skip
            v[LAYOUT.index(name)] = value
        return v

    def scene():
        return [
            *table()[:2],
            Seen(4, (-0.2, -0.32), box((0.30, 0.16, 0.02), -0.2, -0.32), ("box", 0.6), {}),
            Seen(5, (-0.2, 0.36), box((0.024, 0.024, 0.20), -0.2, 0.36), ("cylinder", 0.8), {}),
        ]

    robot = FakeRobot()
    answerer = Answerer(robot)
    answer, status, _ = ask(answerer, "pull object 1 with the hook", scene)
    assert (status, answer) == ("ok", "I pulled object 1 with object 4: nothing changed.")
    assert robot.done == [("tool-pull", 1, 4)]
    answer, status, _ = ask(answerer, "pull object 1 with object 5", scene)
    assert status == "refused" and answer.startswith("I cannot pull with object 5: it looks")
    answer, status, _ = ask(answerer, "push object 1 left with the hook", scene)
    assert status == "refused" and "a hook pulls" in answer
    answer, status, _ = ask(answerer, "pull object 1 with the hook", table)
    assert status == "refused" and answer.startswith("I see no hook")
    assert robot.done == [("tool-pull", 1, 4)]


@pytest.mark.parametrize(
    "text, refusal",
    [
        ("grasp object 1 with object 2", "I cannot grasp with a tool in my hand"),
        ("push object 1 left with object 1", "I cannot push object 1 with itself."),
        ("push object 1 left with object 3", "I cannot see object 3 from here."),
        ("push object 1 left with object 7", "There is no object 7 on the table"),
    ],
)
def test_a_tool_push_that_cannot_be_done_is_refused(text, refusal):
    robot = FakeRobot()
    answer, status, _ = ask(Answerer(robot), text)
    assert status == "refused" and answer.startswith(refusal), answer
    assert robot.done == []


def test_an_object_not_named_yet_goes_out_with_no_noun_as_the_contract_types_it():
    """Before words are learned an object's noun is the placeholder "thing"; the table's
    reply says "" (``NoWord``), which a typed client decodes, not a word off the list."""
    import msgspec

    from bus_schema.language import Named

    unnamed = Seen(id=1, position=(-0.3, 0.0), features=None)
    named = Seen(id=2, position=(-0.3, 0.1), features=None, noun=("cup", 0.9))
    assert unnamed.noun[0] == "thing" and unnamed.said_noun() == ""
    assert named.said_noun() == "cup"
    for seen in (unnamed, named):
        wire = {"id": seen.id, "noun": seen.said_noun(), "confidence": seen.noun[1]}
        assert msgspec.convert(wire, Named).noun == seen.said_noun()
    with pytest.raises(msgspec.ValidationError, match="noun"):
        msgspec.convert({"id": 1, "noun": "thing", "confidence": 0.0}, Named)
