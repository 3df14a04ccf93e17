"""The files the report reads from a data folder, one Struct each, written and read with
msgspec: the novel objects' answers (``novel.json``, ``afford novel``), and the benchmarks'
figures (``label_repeatability.json``, ``names*.json``, ``odd_one_out*.json``,
``plan_success.json``, ``tool_curve.json``; ``tool_plan.json``, ``afford demo --tools``). A
writer builds the
Struct, the report decodes it, so a field renamed on one side fails a test (``read`` names
the file and the field) rather than leaving a page blank."""

from __future__ import annotations

from pathlib import Path
from typing import TypeVar

import msgspec

from bus_schema.bodies import Body
from bus_schema.concept import WordGuess
from bus_schema.words import AnyBehavior, Effect, MovingBehavior, Noun, NoWord, Pair
from services.common.models import save_json


class _File(msgspec.Struct, kw_only=True):
    """The root of a file the report reads (fields a newer writer adds are ignored)."""


# --- novel.json (afford novel) ----------------------------------------------------------


class Placed(msgspec.Struct, kw_only=True):
    """Where and what was spawned (the simulator's ``spawn`` request)."""

    x: float
    y: float
    yaw: float
    body: Body


class NovelTruth(msgspec.Struct, kw_only=True):
    """The simulator's ground truth for the report (never a learner's input): the noun a
    person would use ('' for none of the four) and the tutor's adjectives."""

    noun: Noun | NoWord
    adjectives: dict[Pair, str]


class Check(msgspec.Struct, kw_only=True):
    """One behavior on a novel object: the predicted effect and its probability, and the
    tutor's label of what happened."""

    predicted: Effect
    probability: float
    observed: Effect


class Novel(msgspec.Struct, kw_only=True):
    """One novel object perception saw: its classification by every model (the concept
    service's ``targets``, and its A8) and, when acted on, each behavior's check."""

    name: str
    spec: Placed
    truth: NovelTruth
    targets: dict[str, dict[str, WordGuess]]
    a8: list[float]
    affordances: dict[AnyBehavior, Check] = {}


class Tally(msgspec.Struct, kw_only=True):
    """Predicted effects that happened (``right``) of ``total`` acts; ``majority``: how many
    the baseline that always says the behavior's most frequent effect got (None: no
    baseline)."""

    right: int = 0
    total: int = 0
    majority: int | None = None


class NovelSummary(Tally, kw_only=True):
    """Over every object acted on, and per behavior."""

    per_behavior: dict[AnyBehavior, Tally] = {}


class NovelFile(_File):
    objects: list[Novel]
    affordances: NovelSummary


# --- label_repeatability.json (benchmarks/bench_labels.py) ----------------------------


class ToolRepeatability(msgspec.Struct, kw_only=True):
    placements: int
    repeatability: dict[AnyBehavior, float]
    labels: dict[AnyBehavior, dict[Effect, int]]
    flips: list[list]


class LabelRepeatability(_File):
    """Per behavior the share (%) of placements whose label held when nudged, the labels'
    counts, the flips; per moving behavior and adverb pair the share whose adverb held."""

    placements: int
    seed: int
    directions: int
    repeatability: dict[AnyBehavior, float]
    labels: dict[AnyBehavior, dict[Effect, int]]
    flips: list[list]
    uniform: bool = False
    adverbs: dict[MovingBehavior, dict[str, float]] = {}
    adverbs_moved: dict[MovingBehavior, int] = {}
    tools: ToolRepeatability | None = None


# --- names*.json (benchmarks/bench_names.py) --------------------------------------------


class Kept(msgspec.Struct, kw_only=True):
    kept: int = 0
    of: int = 0


class NamesKept(_File):
    measured: str = "?"
    command: str = "?"
    unmoved: Kept = msgspec.field(default_factory=Kept)
    unmoved_description: Kept = msgspec.field(default_factory=Kept)
    moved: Kept = msgspec.field(default_factory=Kept)
    moved_description: Kept = msgspec.field(default_factory=Kept)
    not_seen_clearly: int = 0
    transcript: str = ""


# --- odd_one_out*.json (benchmarks/bench_odd_one_out.py) -------------------------------


class OddOneOutScore(msgspec.Struct, kw_only=True):
    right: int = 0
    scenes: int = 0
    chance: float = 0.0


class OddOneOutRuns(_File):
    measured: str = "?"
    command: str = "?"
    naming: dict[str, str] = {}
    noun: OddOneOutScore = msgspec.field(default_factory=OddOneOutScore)
    adjective: OddOneOutScore = msgspec.field(default_factory=OddOneOutScore)
    all: OddOneOutScore = msgspec.field(default_factory=OddOneOutScore)
    transcript: str = ""


# --- language_corpus.json (benchmarks/bench_language.py --corpus --json) -----------------


class CorpusRow(msgspec.Struct, kw_only=True):
    """One family of one half: sentences right (the labelled meaning or refusal), of how
    many; and of those labelled with a meaning, how many got one."""

    half: str
    family: str
    right: int
    sentences: int
    understood: int = 0
    meant: int = 0


class LanguageCorpus(_File):
    measured: str = "?"
    command: str = "?"
    sentences: int = 0
    split_seed: int = 0
    rows: list[CorpusRow] = []


# --- plan_success.json (benchmarks/bench_plan_success.py) ------------------------------


class PlanRun(msgspec.Struct, kw_only=True):
    """One run of a plan benchmark: successes (``wins``) of ``n`` with the 95 % Wilson
    interval, steps and re-plans per success (None: no success), the failures' reasons,
    the steps executed and how often the planned effect, the tutor's label and the
    observed category agree; ``within_oracle``: of an oracle's successes, how many."""

    name: str
    wins: int
    n: int
    low: float
    high: float
    steps: float | None
    replans: float | None
    failures: dict[str, int]
    executed: int = 0
    agree: dict[str, float] = {}
    within_oracle: int | None = None


class UniformGoals(msgspec.Struct, kw_only=True):
    n: int
    oracle: int
    runs: list[PlanRun]


class PlanSuccess(_File):
    measured: str = "?"
    command: str = ""
    tolerance: float = 0.06
    reachable: list[PlanRun] = []
    uniform: UniformGoals | None = None


class ToolPlanFigures(_File):
    """``afford demo --tools``: far objects' goals by the six behaviors only and with the
    ``tool`` offered; ``tool_steps``: tool pushes among the steps."""

    trials: int
    seed: int
    tool: str
    summaries: list[PlanRun]
    tool_steps: int


class CurvePoint(msgspec.Struct, kw_only=True):
    """One size of the tool pushes' learning curve: [accuracy, balanced accuracy] (%) on
    the full row (object, tool, relations) and on the two perceived vectors alone."""

    n: int
    relations: list[float]
    halves: list[float]


class CurveBehavior(msgspec.Struct, kw_only=True):
    pushes: int
    common: float
    curve: list[CurvePoint]
    by_object: float
    by_tool: float


class ToolCurve(_File):
    """``benchmarks/bench_tool_curve.py --json data/tool_curve.json``."""

    run: str
    behaviors: dict[AnyBehavior, CurveBehavior]
    seconds: float = 0.0


# --- tool_pull.json (benchmarks/bench_tool_pull.py) ------------------------------------


class PullFigure(msgspec.Struct, kw_only=True):
    """One hook's pulls (or the robot's choice of hook): ``within`` of ``tries`` ended
    upright within the hand's reach, ``planned`` had a plan; the 95 % Wilson interval."""

    tries: int
    within: int
    planned: int
    wilson: list[float]


class PullTry(msgspec.Struct, kw_only=True):
    """One pull: the placement, the label, whether planned (else why not), how far the
    object came toward the body (m), whether it ended within the hand's reach."""

    name: str
    index: int
    label: str
    planned: bool
    reason: str
    moved: float
    within: bool


class ToolPull(_File):
    """``benchmarks/bench_tool_pull.py --json data/tool_pull.json``: per hook ("either":
    the first whose plan reaches), the pulls on the uniform placements beyond the hand."""

    engine: str
    seed: int
    figures: dict[str, PullFigure]
    rows: dict[str, list[PullTry]]


F = TypeVar("F", bound=_File)


class BadFile(ValueError):
    """A data file the report cannot read as its Struct: the file and the field named."""


def read(path: Path, kind: type[F]) -> F:
    """``path`` decoded as ``kind``; BadFile naming the file and the field when it is not."""
    try:
        return msgspec.json.decode(path.read_bytes(), type=kind)
    except msgspec.ValidationError as exc:
        raise BadFile(f"{path}: not a {kind.__name__} file: {exc}") from None
    except msgspec.DecodeError as exc:
        raise BadFile(f"{path}: not JSON: {exc}") from None


def write(path: Path, doc: _File) -> None:
    """``doc`` as indented JSON at ``path``, whole or not at all (the models' writer:
    ``services.common.models.save_json``)."""
    save_json(path, doc)
