"""Messages of the concept service: verb categories, prototypes, adjectives and nouns."""

from __future__ import annotations

from typing import Annotated, Literal

import msgspec

from bus_schema.concept_results import (  # noqa: F401 (the port's replies, re-exported)
    AdverbLearned,
    AdverbScore,
    AdverbSkipped,
    AdverbsLearned,
    Clusters,
    ConceptFigures,
    ConceptRecord,
    CostRow,
    Counts,
    FoldFigure,
    InstanceDistances,
    LearnReply,
    NamingChoice,
    PrototypeScatter,
    PrototypeTables,
    RelativeFigure,
    RelativeLearned,
    Skipped,
    SomFigure,
    SomMap,
    WordFigure,
)
from bus_schema.registry import Port, register
from bus_schema.rpc import Reply, Request
from bus_schema.words import Adjective, Adverb, AdverbPair, MovingBehavior, Noun
from core.distances import DISTANCES

PROTOTYPE_KINDS = ("effect", "adjective", "noun")
#: A distance of thesis 3.5 (core.distances).
Distance = Literal[DISTANCES]


class Learn(Request, tag="learn"):
    """Learn verb categories (SOM types 0-III, SVL), effect prototypes, distances, adjective
    and noun models and prototypes from a run (default: the newest) and the affordance
    service's current predictors. trials: seeded SOM maps per type; epochs: SOM passes."""

    run: str = ""
    seed: int = 0
    trials: Annotated[int, msgspec.Meta(ge=1, le=50)] = 3
    epochs: Annotated[int, msgspec.Meta(ge=1, le=200)] = 10


class Results(Request, tag="results"):
    """The newest group of learned results: those of one data hash (the newest learned;
    of ``run`` if given), one per seed, in seed order, and the figures of the first one's
    model (``figures``: False leaves them out, they take a few seconds to measure)."""

    run: str = ""
    figures: bool = True


class ResultsReply(Reply):
    """records: empty when nothing was learned; figures: None when not asked for or when
    the first record's model could not be loaded (``problem`` says why)."""

    records: list[ConceptRecord]
    figures: ConceptFigures | None = None
    problem: str = ""


class Categories(Request, tag="categories"):
    """The effect categories of the current model, with their sizes."""


class Category(Reply):
    name: str
    size: int
    prototype: dict[str, str]  # table column -> symbols


class CategoriesReply(Reply):
    model: str
    best_som: str
    categories: list[Category]
    soms: dict[str, SomFigure]


class Prototype(Request, tag="prototype"):
    """The prototype of an effect, adjective or noun: symbols by table column, and the
    per-feature means and variances. source: A48 or A8 for adjectives; members: also the
    effect category's instances (for exemplar distances)."""

    kind: Literal[PROTOTYPE_KINDS]
    name: str
    source: Literal["A48", "A8"] = "A48"
    members: bool = False


class PrototypeReply(Reply):
    """means, variances: per feature, in units scaled by ``span`` (each feature's range
    over the run: raw = scaled x span); members (effects, when asked): the category's
    instances in the same scaled units."""

    kind: str
    name: str
    columns: dict[str, str]
    string: str
    features: list[str]
    means: list[float]
    variances: list[float]
    span: list[float]
    members: list[list[float]] = []


class Classify(Request, tag="classify"):
    """Noun and adjectives of an object from its feature vector (the perception layout),
    by every model (A48, A8, appearance, both, A48 + manner), with confidences. ``views``
    instead of ``features``: several snapshots of one object that did not move between
    them (a perception track's); each model's probabilities are the mean over them."""

    features: list[float] = []
    views: list[list[float]] = []


class WordGuess(Reply):
    label: Noun | Adjective
    confidence: float
    probabilities: dict[str, float]


class ClassifyReply(Reply):
    """targets: ``noun`` and each adjective pair -> model name -> guess; a8: the object's
    A8 as the words see it (the object put at the run's median position, as they were
    learned; the mean over the views); naming: target -> the model that names by default
    (the one the by-object cross-validation ranked first, ``afford learn`` prints it);
    views: how many views were fused."""

    targets: dict[str, dict[str, WordGuess]]
    a8: list[float]
    naming: dict[str, str] = {}
    views: int = 1


class Categorise(Request, tag="categorise"):
    """The effect category of an effect vector (after - before, the perception layout)
    under a distance: d_mm (modified Mahalanobis), d_pm (pure), d_e (exemplar)."""

    effect: list[float]
    distance: Distance = "d_mm"


class CategoriseReply(Reply):
    category: str
    distance: str
    distances: dict[str, float]


class Compare(Request, tag="compare"):
    """Is object a more ``adjective`` than object b (thesis 5.1: "is the box taller than
    the cup?")? ``a``, ``b``: their feature vectors (the perception layout)."""

    a: list[float]
    b: list[float]
    adjective: Adjective


class CompareReply(Reply):
    """probability: P(a is more ``adjective`` than b) by each relative model (AS: the
    affordances and the position and size; P: the appearance alone)."""

    adjective: Adjective
    probability: dict[str, float]


class Adverbs(Request, tag="adverbs"):
    """How would ``behavior`` move the object of ``features`` (the perception layout), if
    it moves it (thesis 5.1: near or far, sliding or rolling, smoothly or jerkily)?"""

    features: list[float]
    behavior: MovingBehavior


class AdverbGuess(Reply):
    label: Adverb
    confidence: float


class AdverbsReply(Reply):
    """words: per adverb pair (``near-far``, ``sliding-rolling``, ``smoothly-jerkily``),
    each model's word (A48: the affordances where the object stands; S: the appearance);
    a pair is absent where the run held too few examples of one word for ``behavior``."""

    behavior: MovingBehavior
    words: dict[AdverbPair, dict[str, AdverbGuess]]


CONCEPT_RPC = register(
    Port(
        name="concept.rpc",
        template="{robot}/concept/rpc",
        kind="rpc",
        service="concept",
        users=("planner", "language"),
        doc="verb categories, prototypes, adjective and noun classification, categorisation, "
        "relative adjectives, adverbs, the results kept",
        ops={
            Learn: LearnReply,
            Categories: CategoriesReply,
            Prototype: PrototypeReply,
            Classify: ClassifyReply,
            Categorise: CategoriseReply,
            Compare: CompareReply,
            Adverbs: AdverbsReply,
            Results: ResultsReply,
        },
    )
)
