"""A fake robot and a fixed table for the language's answers (``test_answer.py``,
``test_conversation.py``): no bus, no simulator, the real grammar."""

from __future__ import annotations

import numpy as np

from bus_schema.sim import BEHAVIORS, EFFECTS
from services.language import grammar
from services.language.answer import Refusal, Seen

FALLS = EFFECTS.index("knocked")


class FakeRobot:
    """Pushes knock object 2 (the tall one) over; nothing else happens to anything."""

    def __init__(self, move=(True, ["push-left", "push-left"], ""), plan=()):
        self.done: list[tuple[str, int]] = []
        self.moves: list[tuple[int, float, float]] = []
        self.move_reply = move
        self.plan = list(plan)

    def effects(self, features):
        tall = features[0] > 0.5
        out = {}
        for b in BEHAVIORS:
            p = np.full(len(EFFECTS), 0.02)
            p[FALLS if tall and b.startswith("push") else EFFECTS.index("no-change")] = 0.86
            if tall and b == "push-left":  # the surest way to knock it over
                p[FALLS], p[EFFECTS.index("no-change")] = 0.9, 0.0
            out[b] = p
        return out

    def do(self, behavior, object_id):
        self.done.append((behavior, object_id))
        return "knocked" if object_id == 2 else "no-change"

    def tool_effects(self, features, tool):
        """A tool moves object 1 left or right (the likelier right), never forward."""
        out = {}
        for b, e, p in (
            ("tool-push-left", "moved-left", 0.6),
            ("tool-push-right", "moved-right", 0.8),
            ("tool-push-forward", "no-change", 0.9),
        ):
            row = np.full(len(EFFECTS), (1 - p) / (len(EFFECTS) - 1))
            row[EFFECTS.index(e)] = p
            out[b] = row
        return out

    def do_with(self, behavior, object_id, tool_id):
        self.done.append((behavior, object_id, tool_id))
        return {"tool-push-left": "moved-left", "tool-push-right": "moved-right"}.get(
            behavior, "no-change"
        )

    def move(self, object_id, dx, dy, tool_id=0):
        self.moves.append((object_id, dx, dy) + ((tool_id,) if tool_id else ()))
        if self.move_reply is None:
            raise Refusal("the planner has no concepts yet")
        return self.move_reply

    def plan_effect(self, object_id, effect):
        return self.plan


def table():
    return [
        Seen(1, (-0.3, -0.1), np.array([0.0]), ("box", 0.9), {"short-tall": ("short", 0.8)}),
        Seen(2, (-0.3, 0.1), np.array([1.0]), ("box", 0.7), {"short-tall": ("tall", 0.95)}),
        Seen(3, (-0.4, 0.0), None),  # on the table, not seen by perception
    ]


def ask(answerer, text, scene=table):
    return answerer.ask(grammar.parse(text), scene)
