"""Messages of the concept service: verb categories, prototypes, adjectives and nouns."""

from __future__ import annotations

from typing import Annotated, Literal

import msgspec

from bus_schema.registry import Port, register
from bus_schema.rpc import Reply, Request
from core.distances import DISTANCES
from core.motion import MOVING
from core.vocabulary import PAIR_OF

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


class LearnReply(Reply):
    """model: the model file written; soms: per type, accuracy vs ground truth in %
    (``effect_only``: with the language feature withheld); svl: the SVM baseline's 5-fold
    accuracy; distance_accuracy: % of effects categorised right by each distance (5-fold);
    words: per model and target, 5-fold accuracy (``by_object``: folds grouped by object);
    seconds: per stage; relative: per adjective pair and model (AS, P) the accuracy of
    the relative adjectives over pairs and on novel pairs (or why they were skipped);
    adverbs: per moving behavior and adverb pair, the words' counts, chance and each
    model's (A48, S) accuracy, stratified and by object (or why they were skipped);
    naming: per target (noun, each adjective pair) the model that names by default (the
    first of A48, A8, S, AS by the by-object cross-validation) and ``held_out``, the
    by-object figure of that choice made without the fold it is scored on."""

    model: str
    run: str
    counts: dict
    soms: dict[str, dict]
    svl: dict
    best_som: str
    distance_accuracy: dict[str, float]
    words: dict[str, dict]
    seconds: dict[str, float]
    relative: dict = {}
    adverbs: dict = {}
    naming: dict[str, dict] = {}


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
    soms: dict[str, dict]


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
    label: str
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


Adjective = Literal[tuple(PAIR_OF)]


class Compare(Request, tag="compare"):
    """Is object a more ``adjective`` than object b (thesis 5.1: "is the box taller than
    the cup?")? ``a``, ``b``: their feature vectors (the perception layout)."""

    a: list[float]
    b: list[float]
    adjective: Adjective


class CompareReply(Reply):
    """probability: P(a is more ``adjective`` than b) by each relative model (AS: the
    affordances and the position and size; P: the appearance alone)."""

    adjective: str
    probability: dict[str, float]


MovingBehavior = Literal[MOVING]


class Adverbs(Request, tag="adverbs"):
    """How would ``behavior`` move the object of ``features`` (the perception layout), if
    it moves it (thesis 5.1: near or far, sliding or rolling, smoothly or jerkily)?"""

    features: list[float]
    behavior: MovingBehavior


class AdverbGuess(Reply):
    label: str
    confidence: float


class AdverbsReply(Reply):
    """words: per adverb pair (``near-far``, ``sliding-rolling``, ``smoothly-jerkily``),
    each model's word (A48: the affordances where the object stands; S: the appearance);
    a pair is absent where the run held too few examples of one word for ``behavior``."""

    behavior: str
    words: dict[str, dict[str, AdverbGuess]]


CONCEPT_RPC = register(
    Port(
        name="concept.rpc",
        template="{robot}/concept/rpc",
        kind="rpc",
        service="concept",
        users=("planner", "language"),
        doc="verb categories, prototypes, adjective and noun classification, categorisation, "
        "relative adjectives, adverbs",
        ops={
            Learn: LearnReply,
            Categories: CategoriesReply,
            Prototype: PrototypeReply,
            Classify: ClassifyReply,
            Categorise: CategoriseReply,
            Compare: CompareReply,
            Adverbs: AdverbsReply,
        },
    )
)
