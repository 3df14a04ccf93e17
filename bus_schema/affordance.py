"""Messages of the affordance service: train, evaluate (Table 4.1), predict (A48, A8), info."""

from __future__ import annotations

from bus_schema.registry import Port, register
from bus_schema.rpc import Reply, Request


class Train(Request, tag="train"):
    """Fit one predictor per behavior on a run of the store (default: the newest run).
    selection: ``relief`` (the thesis: ReliefF weight > 0), ``all``, or ``geometry`` (the
    box pose and dimensions only, an ablation)."""

    run: str = ""
    seed: int = 0
    selection: str = "relief"


class TrainReply(Reply):
    """model: the model file written; samples and selected feature counts per behavior."""

    model: str
    run: str
    data_hash: str
    samples: dict[str, int]
    selected: dict[str, int]
    seconds: float


class Evaluate(Request, tag="evaluate"):
    """Stratified k-fold accuracy per behavior (thesis Table 4.1: avg, max, min), in %.
    ``by_object``: folds grouped by object, so that every test object is one the
    predictor never saw (the stricter figure)."""

    run: str = ""
    folds: int = 5
    seed: int = 0
    selection: str = "relief"
    by_object: bool = False


class FoldStats(Reply):
    avg: float
    max: float
    min: float
    folds: list[float]
    samples: int


class EvaluateReply(Reply):
    """skipped: behaviors with too few interactions to cross-validate, and why."""

    run: str
    behaviors: dict[str, FoldStats]
    skipped: dict[str, str] = {}


class Predict(Request, tag="predict"):
    """Effect probabilities of an object (its feature vector, the perception layout) for
    every behavior, with the A48 and A8 affordance vectors (thesis 3.4.2)."""

    features: list[float]


class PredictReply(Reply):
    effects: list[str]
    behaviors: dict[str, list[float]]
    a48: list[float]
    a8: list[float]


class Info(Request, tag="info"):
    """The current model: file, run, data hash, parameters, metrics."""


class InfoReply(Reply):
    model: str
    run: str
    data_hash: str
    behaviors: dict[str, dict]


AFFORDANCE_RPC = register(
    Port(
        name="affordance.rpc",
        template="{robot}/affordance/rpc",
        kind="rpc",
        service="affordance",
        users=("concept", "planner", "language"),
        doc="per-behavior effect predictors: train, evaluate, predict (A48, A8), info",
        ops={Train: TrainReply, Evaluate: EvaluateReply, Predict: PredictReply, Info: InfoReply},
    )
)
