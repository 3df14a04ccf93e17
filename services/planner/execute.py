"""Carrying a plan out (thesis 3.5, Algorithm 2's execution), bus-free.

The loop acts, looks, and judges each step by where the object went: a step is on plan
while the object ends within ``bound`` of the place the step predicted (twice that
effect's own spread, at least ``SURPRISE``); otherwise, when a pause shows the object moved
by hand, or when the plan runs out short of the goal, it re-plans from what it sees. It
stops as soon as the goal holds, after ``max_replans`` re-plans or ``MAX_STEPS`` behaviors.
The thesis's own check, the observed effect's category, is reported beside each step (and
is the judge for an effect goal, which has no place). A behavior that left the object where
it was (within ``SURPRISE`` on the goal's features) is not the first step of a re-plan from
there (``plan.plan``'s ``avoid``): the same state gives the same predictions, so the search
would pick it again; any move of the object clears that.

The world is a small protocol (``ExecutionWorld``): the service implements it over the bus
(simulator, perception, concept), the unit tests over a fake table.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Protocol

import numpy as np

from bus_schema.planner import CHECKS
from services.planner.plan import Plan, PlanGoal, PlanPrototypes, Step

SURPRISE = 0.03  # m: the least miss (or move by hand) that counts as a surprise
MAX_STEPS = 10  # behaviors one execute runs at most, re-plans included


class ExecutionWorld(Protocol):
    def act(self, behavior: str) -> tuple[str, np.ndarray | None]:
        """Run ``behavior`` on the object, let it settle, look: the tutor's label of what
        happened (reported, never used to judge) and the object's perceived features
        (None when it is out of sight)."""

    def look(self) -> np.ndarray | None:
        """A fresh look after a pause (frames from after it): the features, or None."""

    def categorise(self, effect: np.ndarray) -> str:
        """The effect category of an observed effect (after - before)."""

    def wait(self, seconds: float) -> None:
        """Let ``seconds`` pass (someone may move the object meanwhile)."""


@dataclasses.dataclass
class Executed:
    """One behavior carried out: what was planned and observed, the states around it."""

    behavior: str
    planned: str
    observed: str
    label: str
    predicted: np.ndarray
    before: np.ndarray
    after: np.ndarray
    replanned: bool


@dataclasses.dataclass
class ExecutionOutcome:
    success: bool
    steps: list[Executed]
    replans: int
    final: np.ndarray
    reason: str = ""


def bound(protos: PlanPrototypes, effect: str, goal: PlanGoal) -> float:
    """How far from its predicted place an object may end after ``effect`` and still be on
    plan: twice the effect's own spread on the goal's features, at least ``SURPRISE``."""
    var = protos.variances[protos.index(effect)][goal.features]
    return max(SURPRISE, 2.0 * float(np.sqrt(var.sum())))


def reached(goal: PlanGoal, state: np.ndarray, steps: list[Executed]) -> bool:
    if goal.effect:
        return bool(steps) and steps[-1].observed == goal.effect
    left = np.abs(goal.values - state[goal.features])
    return bool(np.all(left <= goal.tolerance))


def _off_course(check: str, done: Executed, step: Step, state, goal: PlanGoal, protos) -> bool:
    """Whether a step went astray, by ``check``: the tutor's label, the observed effect's
    category (always for an effect goal), or where the object went against the bound."""
    if check == "label":
        return done.label != step.effect
    if check == "category" or goal.effect:
        return done.observed != step.effect
    miss = float(np.linalg.norm(state[goal.features] - step.state[goal.features]))
    return miss > bound(protos, step.effect, goal)


def _moved(before, after, goal: PlanGoal) -> bool:
    """Whether the object moved more than ``SURPRISE`` on the goal's features (after a
    step; or, seen after a pause, by hand from where the step left it)."""
    if not goal.features.size:
        return False
    return bool(np.linalg.norm(after[goal.features] - before[goal.features]) > SURPRISE)


def execute(
    world: ExecutionWorld,
    state: np.ndarray,
    goal: PlanGoal,
    protos: PlanPrototypes,
    first: Plan,
    search: Callable[[np.ndarray, frozenset[str]], Plan],
    *,
    max_replans: int = 3,
    pause: float = 0.0,
    on_step: Callable[[Executed], None] | None = None,
    check: str = "position",
) -> ExecutionOutcome:
    """Carry out ``first`` (a found plan from ``state``) in ``world``; ``search(state,
    avoid)`` plans again from a perceived state, not starting with a behavior of ``avoid``.
    ``on_step`` hears of each behavior as it is done. ``check``: what judges a step
    (``CHECKS``): where the object went (the default), the observed effect's category (the
    thesis's), or the tutor's label (an oracle ablation)."""
    if check not in CHECKS:
        raise ValueError(f"check must be one of {CHECKS}, got {check!r}")
    steps: list[Executed] = []
    replans, queue, replanned = 0, list(first.steps), False
    reason = ""
    stalled: set[str] = set()  # what did nothing from the state the object is in
    while queue:
        if len(steps) >= MAX_STEPS:
            reason = f"stopped after {MAX_STEPS} steps"
            break
        step: Step = queue.pop(0)
        label, after = world.act(step.behavior)
        seen_after = after if after is not None else np.zeros_like(state)
        observed = world.categorise(seen_after - state)
        done = Executed(behavior=step.behavior, planned=step.effect, observed=observed,
                        label=label, predicted=step.state, before=state, after=seen_after,
                        replanned=replanned)  # fmt: skip
        steps.append(done)
        if on_step is not None:
            on_step(done)
        replanned = False
        if after is None:
            reason = "the object is out of sight"
            break
        if _moved(state, after, goal) or not goal.features.size:
            stalled.clear()  # it moved: a new place, every behavior may do something here
        else:
            stalled.add(step.behavior)
        state = after
        if reached(goal, state, steps):
            break  # the goal holds: the rest of the plan is not needed
        off_course = _off_course(check, done, step, state, goal, protos)
        moved_by_hand = False
        if pause:
            world.wait(pause)
            moved = world.look()
            if moved is not None:
                moved_by_hand, state = _moved(state, moved, goal), moved
                if reached(goal, state, steps):
                    break
        # re-plan from what is seen when the object is not where the step said, was moved,
        # or the plan is done short of the goal
        if off_course or moved_by_hand or not queue:
            if replans >= max_replans:
                reason = f"gave up after {replans} re-plans"
                break
            replans += 1
            again = search(state, frozenset(stalled))
            if again.found and not again.steps:
                queue = []
                break
            if not again.found:
                reason = f"re-plan failed: {again.reason}"
                break
            queue, replanned = list(again.steps), True
    success = reached(goal, state, steps)
    if not success and not reason:
        reason = "the plan ran out before the goal held"
    return ExecutionOutcome(
        success=success, steps=steps, replans=replans, final=state, reason=reason
    )
