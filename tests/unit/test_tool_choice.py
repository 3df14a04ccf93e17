"""Which object to push with (services/language/tool_choice.py) over a fake robot whose tool
predictions grow with the tool's perceived length: no bus, the real grammar and the real
holdability test on perceived boxes."""

from __future__ import annotations

import numpy as np

from bus_schema.sim import BEHAVIORS, EFFECTS
from core.features import LAYOUT, SIZE
from services.language import grammar
from services.language.answer import Answerer, Seen

NO_CHANGE, LEFT = EFFECTS.index("no-change"), EFFECTS.index("moved-left")
PULLED = EFFECTS.index("pulled")


def box(dims) -> np.ndarray:
    v = np.zeros(SIZE)
    for name, value in zip(("dim_x", "dim_y", "dim_z", "presence"), (*dims, 1.0), strict=True):
        v[LAYOUT.index(name)] = value
    return v


class ToolRobot:
    """The hand moves nothing (no-change 90 %); a tool moves the object left with a
    probability of its length in metres times three (a 30 cm pole: 90 %)."""

    def __init__(self, hand_left: float = 0.05, pulls: bool = False):
        self.hand_left, self.pulls = hand_left, pulls

    def effects(self, features):
        out = {}
        for b in BEHAVIORS:
            p = np.full(len(EFFECTS), 0.0)
            p[LEFT], p[NO_CHANGE] = self.hand_left, 1 - self.hand_left
            out[b] = p
        return out

    def tool_effects(self, features, tool):
        length = float(np.max(tool[[LAYOUT.index(n) for n in ("dim_x", "dim_y", "dim_z")]]))
        out = {}
        for b in ("tool-push-left", "tool-push-right", "tool-push-forward"):
            p = np.zeros(len(EFFECTS))
            left = min(0.95, 3 * length) if b == "tool-push-left" else 0.0
            p[LEFT], p[NO_CHANGE] = left, 1 - left
            out[b] = p
        if self.pulls:  # a hook pulls the object closer with 2.5 times its length
            p = np.zeros(len(EFFECTS))
            p[PULLED] = min(0.95, 2.5 * length)
            p[NO_CHANGE] = 1 - p[PULLED]
            out["tool-pull"] = p
        return out


def scene(with_tools: bool = True) -> list[Seen]:
    out = [Seen(1, (-0.6, 0.0), box((0.06, 0.06, 0.06)), ("box", 0.9)),
           Seen(2, (-0.3, 0.2), box((0.08, 0.08, 0.10)), ("cup", 0.8))]  # fmt: skip
    if with_tools:
        out += [
            Seen(3, (-0.2, 0.36), box((0.024, 0.024, 0.30)), ("cylinder", 0.9),
                 {"thin-thick": ("thin", 0.9)}),
            Seen(4, (-0.2, -0.3), box((0.03, 0.03, 0.15)), ("cylinder", 0.8)),
            Seen(5, (-0.4, -0.3), None, ("cup", 0.7)),  # not seen now: not offered
        ]  # fmt: skip
    return out


def ask(robot, text, table=scene):
    return Answerer(robot).ask(grammar.parse(text), table)


def test_the_longest_reaching_tool_is_chosen_and_why_in_the_predictions():
    answer, status, clauses = ask(ToolRobot(), "what could I use to push the box?")
    assert status == "ok" and clauses[0][0].kind == "which_tool"
    assert answer == (
        "I would use object 3 (a thin cylinder): 90 % that tool-push-left with it makes "
        "object 1 move left (the others: object 4 45 %); by hand: 5 % that push-left makes it "
        "move left."
    )


def test_the_hand_when_it_does_as_well_and_nothing_when_nothing_is_likely():
    answer, status, _ = ask(ToolRobot(hand_left=0.95), "which tool should i push the box with?")
    assert status == "ok" and answer.startswith("My hand will do (by hand: 95 % that push-left")
    short = lambda: [s for s in scene() if s.id != 3]  # noqa: E731 - only the 15 cm stick
    robot = ToolRobot()
    answer, _, _ = ask(robot, "with what could i push the box left?", short)
    assert answer.startswith("Nothing here makes that likely: the best tool is object 4")


def test_no_tool_on_the_table_a_pull_and_a_named_tool_are_refused_by_name():
    answer, status, _ = ask(ToolRobot(), "what could i use to push the box", lambda: scene(False))
    assert status == "refused" and answer.startswith("I see nothing on the table I could push")
    answer, status, _ = ask(ToolRobot(), "what could i use to pull the box")
    assert status == "refused" and answer.startswith("I see nothing on the table I could pull")
    assert "(a hook)" in answer  # the sticks on the table do not pull
    try:
        grammar.parse("what could i use to push the box with object 3")
    except grammar.NotUnderstood as exc:
        assert "not both" in str(exc)
    else:
        raise AssertionError("a question naming its own tool was parsed")


def test_a_pull_chooses_among_what_looks_like_a_hook():
    """ "what could I use to pull ...": only the objects perception sees as hooks are weighed
    (the sticks do not pull); a predictor with no pull learned says so."""

    def hooks():
        return [*scene(), Seen(6, (-0.2, -0.32), box((0.30, 0.16, 0.02)), ("box", 0.5)),
                Seen(7, (-0.2, 0.32), box((0.20, 0.10, 0.02)), ("box", 0.5))]  # fmt: skip

    answer, status, _ = ask(ToolRobot(pulls=True), "what could I use to pull object 1?", hooks)
    assert status == "ok" and answer == (
        "I would use object 6 (a box): 75 % that tool-pull with it makes object 1 come closer "
        "(the others: object 7 50 %); by hand: 0 % that pull makes it come closer."
    )
    answer, status, _ = ask(ToolRobot(), "what could I use to pull object 1?", hooks)
    assert status == "refused" and answer == "I have not learned to pull with a tool yet."


#: Ten ways to name a tool, written before any was tried on the grammar (2026-12-24): six
#: parsed then; the fronted "with ..." and "use ... to ..." forms were added after; three use
#: words the robot has no concept for (long, cube, pole) and are refused naming them.
TOOL_SENTENCES = {
    "push the box left with the thin cylinder": "act",
    "push the ball right using the long box": ["long"],
    "use the pole to push the cube forward": ["cube"],  # "pole": read as a misspelt "push"
    "could you push the ball left with the thin one": "act",
    "with the thin cylinder, push the box right": "act",
    "move the ball left with the long box": ["long"],
    "what happens if I push the box left with the thin cylinder?": "what_happens",
    "what could I use to push the far box?": "which_tool",
    "which object should I push the ball right with?": "which_tool",
    "push it forward with the tall thin box": "act",
}


def test_the_ten_tool_sentences_parse_or_name_the_words_outside_the_vocabulary():
    for text, expected in TOOL_SENTENCES.items():
        if isinstance(expected, list):
            try:
                grammar.parse(text)
            except grammar.UnknownWords as exc:
                assert sorted(exc.words) == sorted(expected), text
            else:
                raise AssertionError(f"parsed: {text}")
            continue
        (meaning,) = grammar.parse(text)
        assert meaning.kind == expected, text
        if expected != "which_tool":
            assert meaning.tool is not None, text  # the object to push with, by its words


#: Ten ways to ask for a pull with the hook, written before any was tried on the grammar
#: (2026-12-25): eight parsed; "bring ... closer" (a move) and "drag ... over" (read as
#: "pull ... over") are sentences the grammar has no room for yet, and say so.
HOOK_SENTENCES = {
    "pull the ball with the hook": "act",
    "pull the ball closer with the hook": "act",
    "use the hook to pull the box": "act",
    "with the hook, pull the cup": "act",
    "what happens if I pull the ball with the hook?": "what_happens",
    "what could I use to pull the far box?": "which_tool",
    "bring the cup closer with the hook": None,
    "pull object 1 using object 2": "act",
    "could you pull the tall cylinder with the hook please": "act",
    "drag the ball over with the hook": None,
}


def test_the_ten_hook_sentences_parse_to_a_pull_with_the_hook_or_say_they_are_not_understood():
    for text, expected in HOOK_SENTENCES.items():
        if expected is None:
            try:
                grammar.parse(text)
            except grammar.NotUnderstood as exc:
                assert "not the sentence" in str(exc), text
            else:
                raise AssertionError(f"parsed: {text}")
            continue
        (meaning,) = grammar.parse(text)
        assert (meaning.kind, meaning.behavior) == (expected, "pull"), text
        if expected != "which_tool":
            tool = meaning.tool
            assert tool.shape == "hook" or tool.number == 2, text
