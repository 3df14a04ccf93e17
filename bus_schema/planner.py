"""Messages of the planner: plan and execute behavior sequences towards a goal."""

from __future__ import annotations

from typing import Annotated, Literal

import msgspec

from bus_schema.concept import Distance
from bus_schema.header import Message
from bus_schema.registry import Port, register
from bus_schema.rpc import Reply, Request
from bus_schema.words import EFFECTS, AnyBehavior, Effect, NoWord

#: How close (m) a position goal must be reached.
Tolerance = Annotated[float, msgspec.Meta(ge=0.005, le=0.2)]


class _Goal(Reply, tag_field="kind"):
    """What the object should become: one of the goal kinds, tagged by ``kind``."""


class PositionGoal(_Goal, tag="position"):
    """Its centre at (x, y) on the table (m, robot frame), within ``tolerance`` m."""

    x: float
    y: float
    tolerance: Tolerance = 0.04


class OffsetGoal(_Goal, tag="offset"):
    """Moved by (dx, dy) m from where it is now ("20 cm to the left" is dy = -0.2)."""

    dx: float = 0.0
    dy: float = 0.0
    tolerance: Tolerance = 0.04


class EffectGoal(_Goal, tag="effect"):
    """A named effect brought about (``grasped``, ``knocked``, ``disappeared``, ...)."""

    effect: Literal[EFFECTS]


#: A goal on the wire: ``{"kind": "position", "x": ..., "y": ...}``, ``{"kind": "offset",
#: "dy": -0.2}`` or ``{"kind": "effect", "effect": "grasped"}``.
Goal = PositionGoal | OffsetGoal | EffectGoal
GOAL_KINDS = ("position", "offset", "effect")


class PlanRequest(Request, tag="plan"):
    """Plan (not execute) a behavior sequence taking the object to the goal: breadth-first
    over effect prototypes, depth <= 5, the distance d_mm, d_pm or d_e ranking effects.
    object: the simulator's object id (0: the only object on the table); beam: effects
    expanded per node, nearest first; min_probability: an effect no behavior produces
    with at least this probability is not available. tool: another object on the table
    the robot may push with (thesis 5.1): the tool pushes join the six behaviors, each
    effect produced by whichever the predictors give the likelier (0: the hand only).
    choose_tool (not with ``tool``): the robot chooses what to hold, from every other object
    on the table perception sees as one a hand could push with (``core.tool_relations.
    holdable``) or pull with (``hooked``), or none: a plan for each, the one reaching the
    goal in the fewest steps (then the likeliest) kept, the hand's on a tie."""

    goal: Goal
    distance: Distance = "d_mm"
    object: int = 0
    tool: Annotated[int, msgspec.Meta(ge=0)] = 0
    choose_tool: bool = False
    max_depth: Annotated[int, msgspec.Meta(ge=1, le=5)] = 5
    beam: Annotated[int, msgspec.Meta(ge=1, le=8)] = 3
    min_probability: Annotated[float, msgspec.Meta(gt=0, le=1)] = 0.2


class PlannedStep(Reply):
    behavior: AnyBehavior
    effect: Effect
    probability: float
    distance: float
    position: list[float]  # predicted x, y, z after the step (m)


class ToolOption(Reply):
    """One tool the planner weighed (``choose_tool``; 0: the hand alone): whether its plan
    reaches the goal, in how many steps, how likely, and how far short it ends (m)."""

    tool: int
    found: bool
    steps: int
    probability: float
    remaining: float


class PlanReply(Reply):
    """found: a plan reaches the goal; steps: the chosen path with its predicted states;
    probability: the product of the steps' probabilities; remaining: how far the last
    predicted state is from the goal (m or, for an effect goal, 0); expanded: search
    nodes; reason: why not, when not found; tool: what the plan holds (0: nothing);
    options: with ``choose_tool``, every tool weighed."""

    found: bool
    steps: list[PlannedStep]
    probability: float
    remaining: float
    expanded: int
    start: list[float]
    reason: str = ""
    tool: int = 0
    options: list[ToolOption] = []


#: what may judge an executed step (``Execute.check``)
CHECKS = ("position", "category", "label")


class Execute(PlanRequest, tag="execute"):
    """Plan, then run the plan in the simulator step by step, perceiving the object after
    each; stop as soon as the goal holds; re-plan from what is seen (at most ``max_replans``
    times, 10 behaviors in all) when the object ends further from the predicted place than
    twice the effect's spread (3 cm at least), was moved during a pause, or the plan ran out
    short of the goal (for an effect goal: when the observed effect is not the planned one).
    Each step also reports the observed effect's category (the thesis's check). pause:
    seconds between steps (to watch, or to move the object by hand). check: what judges a
    step, for ablations: ``position`` (the above), ``category`` (the thesis's: re-plan when
    the observed effect's category is not the planned effect), ``label`` (an oracle for
    benchmarks: the simulator tutor's label of what happened, ground truth the robot does
    not have). Progress goes out on icub/planner/progress. The other fields are plan's."""

    max_replans: Annotated[int, msgspec.Meta(ge=0, le=10)] = 3
    pause: Annotated[float, msgspec.Meta(ge=0, le=30)] = 0.0
    check: Literal[CHECKS] = "position"


class TraceStep(Reply):
    """One executed step: planned vs observed effect (the observed one categorised by the
    request's distance; ``label``: the simulator tutor's), positions (m)."""

    behavior: AnyBehavior
    planned: Effect
    observed: Effect
    label: Effect | NoWord  # "" unless ``check`` is ``label``
    predicted: list[float]
    before: list[float]
    after: list[float]
    replanned: bool


class ExecuteReply(Reply):
    """success: the goal holds on the perceived final state; replans: how many."""

    success: bool
    steps: list[TraceStep]
    replans: int
    final: list[float]
    reason: str = ""
    tool: int = 0  # the tool the plan holds (0: the hand alone)


class PlannerProgress(Message, frozen=True, kw_only=True):
    """One executed step of an execute request (``done`` on the last message; every
    request ends with one, ``step`` 0 and ``reason`` when no plan was found)."""

    request: int
    step: int
    behavior: AnyBehavior | NoWord  # "" on a done message with no step
    planned: Effect | NoWord
    observed: Effect | NoWord
    replanned: bool
    done: bool = False
    success: bool = False
    reason: str = ""  # on the done message of a request that found no plan: why

    SCHEMA = "planner.Progress"
    VERSION = 1


PLANNER_RPC = register(
    Port(
        name="planner.rpc",
        template="{robot}/planner/rpc",
        kind="rpc",
        service="planner",
        users=("language",),
        doc="multi-step plans over effect prototypes: plan, execute with re-planning",
        ops={PlanRequest: PlanReply, Execute: ExecuteReply},
    )
)
PLANNER_PROGRESS = register(
    Port(
        name="planner.progress",
        template="{robot}/planner/progress",
        kind="stream",
        service="planner",
        users=("console",),
        doc="each executed step: planned vs observed effect, re-plans",
        message=PlannerProgress,
    )
)
