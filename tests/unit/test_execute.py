"""The planner's execution loop (services/planner/execute.py) against a fake table: no bus,
no simulator. The state is (x, y, presence); a push moves the object 10 cm in y."""

from __future__ import annotations

import numpy as np
import pytest

from services.planner import execute as ex
from services.planner.plan import Plan, PlanGoal, PlanPrototypes, Step

PUSH = 0.10  # m per push-right (the effect's mean)
PROTOS = PlanPrototypes(
    ["moved-right", "no-change"],
    np.array([[0.0, PUSH, 0.0], [0.0, 0.0, 0.0]]),
    np.array([[1e-4, 1e-4, 0.0], [1e-6, 1e-6, 0.0]]),  # sd 1 cm: bound = 3 cm (SURPRISE)
    np.ones((2, 3), bool),
    [np.zeros((3, 3)), np.zeros((3, 3))],
)


class Table:
    """A fake world: each push moves the object by ``moves[k]`` in y (default PUSH); a
    hand may move it during a pause; it can fall out of sight after a given push."""

    def __init__(self, y: float = 0.0, moves=(), hand=None, gone_after: int | None = None):
        self.state = np.array([-0.3, y, 1.0])
        self.moves = list(moves)
        self.hand = dict(hand or {})  # pause number -> dy
        self.gone_after = gone_after
        self.pushes = self.pauses = 0
        self.done: list[str] = []

    def act(self, behavior: str):
        assert behavior in ("push-right", "tool-push-right")
        self.done.append(behavior)
        self.pushes += 1
        dy = self.moves.pop(0) if self.moves else PUSH
        self.state = self.state + [0.0, dy, 0.0]
        if self.gone_after is not None and self.pushes >= self.gone_after:
            return "disappeared", None
        return "moved-right", self.state.copy()

    def look(self):
        return self.state.copy()

    def categorise(self, effect):
        return "moved-right" if effect[1] > 0.05 else "no-change"

    def wait(self, seconds: float) -> None:
        self.pauses += 1
        self.state = self.state + [0.0, self.hand.get(self.pauses, 0.0), 0.0]


def pushes_to(goal_y: float):
    """A search that plans the pushes from a state to ``goal_y`` (what the real one finds
    on this table)."""

    def search(state, avoid=frozenset()) -> Plan:
        n = int(round((goal_y - state[1]) / PUSH))
        if n < 0:
            return Plan(False, [], abs(goal_y - state[1]), 1, reason="no behavior moves it back")
        steps, s = [], state.copy()
        for _ in range(n):
            s = s + [0.0, PUSH, 0.0]
            steps.append(Step("push-right", "moved-right", 0.9, 0.0, s.copy()))
        return Plan(True, steps, 0.0, n + 1)

    return search


def goal_y(y: float) -> PlanGoal:
    return PlanGoal(features=np.array([1]), values=np.array([y]), tolerance=np.array([0.04]))


def run(table, goal, **kw):
    search = pushes_to(goal.values[0])
    return ex.execute(table, table.state.copy(), goal, PROTOS, search(table.state), search, **kw)


def test_a_plan_that_goes_as_predicted_reaches_the_goal_without_a_replan():
    table = Table()
    out = run(table, goal_y(0.30))
    assert out.success and out.replans == 0 and table.pushes == 3
    assert [s.observed for s in out.steps] == ["moved-right"] * 3
    assert out.final[1] == pytest.approx(0.30) and out.reason == ""


def test_it_stops_as_soon_as_the_goal_holds():
    table = Table(moves=[0.21])  # the first push slides twice as far: the goal holds already
    out = run(table, goal_y(0.20))
    assert out.success and table.pushes == 1 and len(out.steps) == 1


def test_a_step_that_ends_off_its_predicted_place_replans_from_what_is_seen():
    table = Table(moves=[0.02])  # a push that hardly moves it: 8 cm short, beyond the bound
    out = run(table, goal_y(0.20))
    assert out.success and out.replans == 1 and table.pushes == 3
    assert out.steps[1].replanned and not out.steps[0].replanned
    assert out.steps[0].observed == "no-change"  # the thesis's check, reported


def test_a_miss_within_the_effects_spread_is_not_a_surprise():
    table = Table(moves=[0.08, 0.12])  # 2 cm off each time: within the 3 cm bound
    out = run(table, goal_y(0.20))
    assert out.success and out.replans == 0 and table.pushes == 2


def test_an_object_moved_by_hand_during_a_pause_is_replanned_from_where_it_is():
    table = Table(hand={1: 0.10})  # after the first push someone pushes it 10 cm further
    out = run(table, goal_y(0.40), pause=1.0)
    assert out.success and out.replans == 1 and table.pushes == 3  # one push saved
    assert table.pauses >= 1


def test_out_of_sight_stops_with_the_reason():
    table = Table(gone_after=1)
    out = run(table, goal_y(0.30))
    assert not out.success and out.reason == "the object is out of sight"
    assert len(out.steps) == 1


def test_replans_are_capped():
    table = Table(moves=[0.0] * 20)  # it never moves
    out = run(table, goal_y(0.30), max_replans=2)
    assert not out.success and out.replans == 2 and out.reason == "gave up after 2 re-plans"


def test_the_total_number_of_behaviors_is_capped():
    table = Table(moves=[0.0] * 50)
    out = run(table, goal_y(0.30), max_replans=100)
    assert not out.success and len(out.steps) == ex.MAX_STEPS
    assert out.reason == f"stopped after {ex.MAX_STEPS} steps"


def test_an_effect_goal_is_judged_by_the_observed_category():
    table = Table(moves=[0.0, PUSH])  # the first push does nothing
    goal = PlanGoal(effect="moved-right")

    def search(state, avoid=frozenset()):
        return Plan(True, [Step("push-right", "moved-right", 0.9, 0.0, state)], 0.0, 1)

    out = ex.execute(table, table.state.copy(), goal, PROTOS, search(table.state), search)
    assert (
        out.success
        and out.replans == 1
        and [s.observed for s in out.steps]
        == [
            "no-change",
            "moved-right",
        ]
    )


def test_the_step_check_ablations_judge_by_the_category_or_the_tutors_label():
    """A push that hardly moves the object (2 cm) but that the fake tutor still calls
    moved-right: judged by position or by the observed category (no-change) it is a
    surprise at once; judged by the tutor's label it is on plan, and the re-plan waits
    until the plan runs out short of the goal."""
    by_position = run(Table(moves=[0.02]), goal_y(0.20))
    by_category = run(Table(moves=[0.02]), goal_y(0.20), check="category")
    by_label = run(Table(moves=[0.02]), goal_y(0.20), check="label")
    for out in (by_position, by_category, by_label):
        assert out.success and out.replans == 1 and len(out.steps) == 3
    assert by_position.steps[1].replanned and by_category.steps[1].replanned
    assert not by_label.steps[1].replanned and by_label.steps[2].replanned
    with pytest.raises(ValueError, match="check"):
        run(Table(), goal_y(0.20), check="vibes")


def test_a_step_that_did_nothing_is_not_the_first_step_of_the_re_plan_from_there():
    """The first push leaves the object where it was: the re-plan from the same place (the
    same predictions) is asked to avoid it and takes the other way; a move clears that."""
    table = Table(moves=[0.0, PUSH, 0.0, PUSH, PUSH])
    asked = []

    def search(state, avoid=frozenset()):
        asked.append(set(avoid))
        way = "tool-push-right" if "push-right" in avoid else "push-right"
        n = int(round((0.3 - state[1]) / PUSH))
        s, steps = state.copy(), []
        for _ in range(n):
            s = s + [0.0, PUSH, 0.0]
            steps.append(Step(way, "moved-right", 0.9, 0.0, s.copy()))
        return Plan(True, steps, 0.0, n + 1)

    out = ex.execute(table, table.state.copy(), goal_y(0.3), PROTOS, search(table.state), search)
    assert out.success and table.done == [
        "push-right", "tool-push-right", "tool-push-right", "push-right", "push-right",
    ]  # fmt: skip
    assert asked == [set(), {"push-right"}, {"tool-push-right"}]
