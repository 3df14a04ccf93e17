"""Messages of the affordance service: the experience store it owns (begin_run, record,
runs, keys, interactions), train, evaluate (Table 4.1) and the evaluations kept, predict
(A48, A8), info."""

from __future__ import annotations

from typing import Annotated, Literal

import msgspec

from bus_schema.arrays import NDArray
from bus_schema.registry import Port, register
from bus_schema.rpc import Reply, Request
from bus_schema.words import (
    EFFECTS,
    AnyBehavior,
    Behavior,
    Effect,
    ToolBehavior,
)
from core.experience import Truth

#: Feature selections of ``train`` and ``evaluate``: the thesis's ReliefF weight > 0, every
#: feature, or the box pose and size only (an ablation).
SELECTIONS = ("relief", "all", "geometry")
MANY = 20_000  # rows a predict_many takes (a thesis-size run has 2,478 interactions)
Selection = Literal[SELECTIONS]
#: A tool run (pushes with a held object, ``afford collect --tools``) is named after the
#: run of the hand's behaviors it goes with; each interaction's features are the pushed
#: object's (the perception layout) followed by the tool's (``TOOL_PREFIX`` + each name).
TOOLS_SUFFIX = "-tools"
TOOL_PREFIX = "tool."


def tools_run(run: str) -> str:
    """The name of the tool run that goes with ``run``."""
    return run + TOOLS_SUFFIX


def is_tools_run(run: str) -> bool:
    return run.endswith(TOOLS_SUFFIX)


#: the suffix of a run collected on the uniform placements (``afford collect --uniform``)
UNIFORM_SUFFIX = "-uniform"


def is_uniform_run(run: str) -> bool:
    return run.endswith(UNIFORM_SUFFIX)


#: A run's name: what ``afford collect --run`` takes (letters, digits, ``-_.``); where it
#: may be left out (``RunName``) the empty name means the newest run (the newest that is
#: not a tool run nor a uniform one).
NewRunName = Annotated[str, msgspec.Meta(pattern=r"^[A-Za-z0-9_.-]{1,64}$")]
RunName = Annotated[str, msgspec.Meta(pattern=r"^[A-Za-z0-9_.-]{0,64}$")]


class InteractionRecord(Reply):
    """One interaction as the store keeps it (thesis 3.2): its key (object, placement,
    behavior, seed), the tutor's label, the features before and after (the run's layout
    order), ground truth (``core.experience.Truth``: noun, adjectives, ``unseen``, the
    outcome's flags, the true poses; never a learner's input) and
    the object's pose series during the behavior (N x 8 float64: t, x, y, z, qx, qy, qz, qw;
    empty unless asked for)."""

    object: str
    placement: int
    behavior: AnyBehavior
    seed: int
    label: Literal[EFFECTS]
    before: list[float]
    after: list[float]
    truth: Truth
    samples: NDArray


class BeginRun(Request, tag="begin_run"):
    """Declare a run and its feature layout (a second call must give the same layout);
    config: the collection's settings, kept with the run (free-form: the settings of
    whichever collector made it, stored and given back as they came)."""

    run: NewRunName
    layout: Annotated[list[str], msgspec.Meta(min_length=1)]
    config: dict = {}


class RunInfo(Reply):
    """A run in the store: its ``config`` as ``begin_run`` got it (free-form), its layout's
    length (``features``) and how many interactions it holds."""

    run: str
    created: float
    config: dict
    features: int
    count: int


class Record(Request, tag="record"):
    """Store one interaction in its own transaction; recording a key that is already
    stored changes nothing (``stored`` false), so a re-run never duplicates."""

    run: NewRunName
    interaction: InteractionRecord


class RecordReply(Reply):
    stored: bool
    count: int


class Runs(Request, tag="runs"):
    """The store's runs, oldest first, with their sizes."""


class RunsReply(Reply):
    store: str
    runs: list[RunInfo]


class Keys(Request, tag="keys"):
    """The (object, placement, behavior, seed) keys already stored for a run (what a
    resumed collection skips)."""

    run: RunName = ""


class KeysReply(Reply):
    run: str
    keys: list[tuple[str, int, str, int]]


class Interactions(Request, tag="interactions"):
    """A run's interactions in key order, ``limit`` from ``offset`` (default run: the
    newest); ``next`` is the offset of the next chunk, -1 after the last one.
    samples: include the pose series (large: ~5 kB per interaction)."""

    run: RunName = ""
    offset: Annotated[int, msgspec.Meta(ge=0)] = 0
    limit: Annotated[int, msgspec.Meta(ge=1, le=2000)] = 500
    samples: bool = False


class InteractionsReply(Reply):
    run: str
    layout: list[str]
    total: int
    offset: int
    next: int
    items: list[InteractionRecord]


class Train(Request, tag="train"):
    """Fit one predictor per behavior on a run of the store (default: the newest run).
    On a tool run the predictors are the tool pushes' (``predict_tools`` serves them), kept
    beside the six behaviors' (which ``predict`` serves, unchanged). selection: ``relief``
    (the thesis: ReliefF weight > 0), ``all``, or ``geometry`` (the box pose and
    dimensions only, an ablation)."""

    run: RunName = ""
    seed: int = 0
    selection: Selection = "relief"


class TrainReply(Reply):
    """model: the model file written; samples, selected feature counts and effect counts
    per behavior."""

    model: str
    run: str
    data_hash: str
    samples: dict[str, int]
    selected: dict[str, int]
    seconds: float
    labels: dict[AnyBehavior, dict[Effect, int]] = {}


class Evaluate(Request, tag="evaluate"):
    """Stratified k-fold accuracy per behavior (thesis Table 4.1: avg, max, min), in %.
    ``by_object``: folds grouped by object, so that every test object is one the
    predictor never saw (the stricter figure); ``by_tool`` (a tool run only, not with
    ``by_object``): grouped by the tool held, every test tool one it never saw."""

    run: RunName = ""
    folds: Annotated[int, msgspec.Meta(ge=2, le=20)] = 5
    seed: int = 0
    selection: Selection = "relief"
    by_object: bool = False
    by_tool: bool = False


class FoldStats(Reply):
    """A behavior's fold accuracies (%); ``balanced``: the mean over the effects it
    produced of each one's recall in the out-of-fold predictions (%), which a predictor
    always guessing the commonest effect scores 100 / (the number of effects) on."""

    avg: float
    max: float
    min: float
    folds: list[float]
    samples: int
    balanced: float = 0.0


class EvaluateReply(Reply):
    """skipped: behaviors with too few interactions to cross-validate, and why."""

    run: str
    behaviors: dict[AnyBehavior, FoldStats]
    skipped: dict[str, str] = {}


class Evaluation(Reply):
    """One ``evaluate`` as the affordance service keeps it (its ``models/`` folder) and
    serves it (``evaluations``): the request's parameters, the run and its data hash, the
    tutor's labels per behavior (effect -> count), each behavior's fold figures, the
    behaviors skipped and why, and each behavior's out-of-fold confusion matrix (rows:
    the tutor's label, columns: the prediction, both in ``effects`` order)."""

    run: str
    data_hash: str
    folds: int
    seed: int
    selection: str
    by_object: bool
    labels: dict[AnyBehavior, dict[Effect, int]]
    seconds: float
    behaviors: dict[AnyBehavior, FoldStats]
    skipped: dict[str, str] = {}
    confusion: dict[str, list[list[int]]] = {}
    effects: list[Effect] = msgspec.field(default_factory=lambda: list(EFFECTS))
    by_tool: bool = False


#: Which runs' evaluations ``evaluations`` looks among: the hand's behaviors on the
#: placements with margins, the same on uniform placements, or the tool pushes.
EvaluationKind = Literal["hand", "uniform", "tools"]


class Evaluations(Request, tag="evaluations"):
    """The newest group of evaluations of one kind: those of one data hash (the newest
    evaluated), one per fold seed, in seed order. ``run``: that run's newest (default:
    whichever run of ``kind`` was evaluated last); ``selection``, ``by_object`` and
    ``by_tool`` as ``evaluate`` took them. An empty list when none was made."""

    run: RunName = ""
    kind: EvaluationKind = "hand"
    selection: Selection = "relief"
    by_object: bool = False
    by_tool: bool = False


class EvaluationsReply(Reply):
    evaluations: list[Evaluation]


class Predict(Request, tag="predict"):
    """Effect probabilities of an object (its feature vector, the perception layout) for
    every behavior, with the A48 and A8 affordance vectors (thesis 3.4.2)."""

    features: list[float]


class PredictReply(Reply):
    effects: list[Effect]
    behaviors: dict[Behavior, list[float]]
    a48: list[float]
    a8: list[float]


class PredictMany(Request, tag="predict_many"):
    """The A48 and A8 affordance vectors of many objects at once (a row each, the
    perception layout): what the concept learner asks for every instance of a run."""

    features: Annotated[list[list[float]], msgspec.Meta(max_length=MANY)]


class PredictManyReply(Reply):
    a48: list[list[float]]
    a8: list[list[float]]


class PredictTools(Request, tag="predict_tools"):
    """Effect probabilities of each tool behavior (``TOOL_BEHAVIORS``) on an object
    (``features``, the perception layout) with a tool (``tool``, the tool's perceived
    features, the same layout): the tool predictor a tool run trained (``train`` on it).
    Only the behaviors the tool looks fit for (``core.tool_relations.can_do``: a stick's
    pushes, a hook's pull); every one trained when it looks like neither."""

    features: list[float]
    tool: list[float]


class PredictToolsReply(Reply):
    """model: the tool predictor's file; behaviors: per tool behavior, 8 probabilities."""

    model: str
    effects: list[Effect]
    behaviors: dict[ToolBehavior, list[float]]


class Info(Request, tag="info"):
    """The current model: file, run, data hash, parameters, metrics; ``tools``: the tool
    pushes' predictor instead (its ``selected`` index ``core.tool_relations.layout()``)."""

    tools: bool = False


class BehaviorInfo(Reply):
    """One behavior's predictor: its training samples and their effect labels (commonest
    first), the features ReliefF kept (layout indices), the parameters the inner
    cross-validation chose (free-form: the SVM's, by name, and the feature counts tried) and
    ``constant``: the one label of a behavior that only ever had one ('' when fitted)."""

    samples: int
    labels: dict[Effect, int]
    selected: list[int]
    params: dict
    constant: str = ""


class InfoReply(Reply):
    model: str
    run: str
    data_hash: str
    behaviors: dict[AnyBehavior, BehaviorInfo]


AFFORDANCE_RPC = register(
    Port(
        name="affordance.rpc",
        template="{robot}/affordance/rpc",
        kind="rpc",
        service="affordance",
        users=("experiment", "concept", "planner", "language", "console"),
        doc="the experience store (begin_run, record, runs, keys, interactions) and the "
        "per-behavior effect predictors: train, evaluate (evaluations: those kept), "
        "predict (A48, A8), predict_many, predict_tools (the tool pushes'), info",
        ops={
            BeginRun: RunInfo,
            Record: RecordReply,
            Runs: RunsReply,
            Keys: KeysReply,
            Interactions: InteractionsReply,
            Train: TrainReply,
            Evaluate: EvaluateReply,
            Evaluations: EvaluationsReply,
            Predict: PredictReply,
            PredictMany: PredictManyReply,
            PredictTools: PredictToolsReply,
            Info: InfoReply,
        },
    )
)
