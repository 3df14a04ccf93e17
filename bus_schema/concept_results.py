"""The concept service's results, typed: what ``learn`` answers, what the service keeps
of each learning (``ConceptRecord``) and the figures it draws from a model
(``ConceptFigures``), served by ``results``. A figure that could not be made is a
``Skipped`` (its reason) in a tagged union beside the learned one (``result``: "learned"
or "skipped")."""

from __future__ import annotations

from bus_schema.rpc import Reply
from bus_schema.words import AdverbPair, Effect, MovingBehavior


class Skipped(Reply, tag="skipped", tag_field="result"):
    """A figure not made, and why (too few examples, no simulator for the true sizes...)."""

    why: str


class SomFigure(Reply):
    """A SOM type's accuracy vs ground truth in % (the best of ``trials``, each trial's
    figure); ``effect_only``: the same map with the language feature withheld (None for
    Type-0, which never had it); ``kind``: Type-0's best kind of map (I, II or III)."""

    accuracy: float
    trials: list[float]
    effect_only: float | None = None
    kind: str = ""


class FoldFigure(Reply):
    """A k-fold accuracy in %: the mean and each fold's."""

    avg: float
    folds: list[float]


class Counts(Reply):
    """What learning saw: interactions (unseen left out), noun instances, labels' counts."""

    interactions: int
    instances: int
    labels: dict[Effect, int]


class WordFigure(Reply, tag="learned", tag_field="result"):
    """A word model's 5-fold accuracy in % (``folds``), and with the folds grouped by object
    (``by_object``, ``by_object_folds``: every test object unseen in training)."""

    model: str
    target: str
    avg: float
    folds: list[float]
    by_object: float
    by_object_folds: list[float]


class NamingChoice(Reply):
    """The model that names a target by default (first by the by-object folds) and
    ``held_out``: the by-object figure of that choice made without the fold it is scored on."""

    model: str
    held_out: float


class RelativeFigure(Reply):
    """A relative-adjective model of one pair: ``pairs`` of objects compared, the 5-fold
    accuracy over pairs and on novel pairs (both objects unseen) in %, None when no fold
    could be scored; ``novel_tested``: the novel pairs scored."""

    pairs: float
    avg: float | None
    novel_pairs: float | None
    novel_tested: float


class RelativeLearned(Reply, tag="learned", tag_field="result"):
    """Adjective pair -> model (AS, P) -> its figures."""

    pairs: dict[str, dict[str, RelativeFigure]]


class AdverbScore(Reply):
    """An adverb model's accuracy in %: stratified folds and folds grouped by object."""

    avg: float
    by_object: float


class AdverbLearned(Reply, tag="learned", tag_field="result"):
    """One behavior's adverb pair: its moves (``n``), each word's count, chance (the
    commoner word), and each model's score (A48, S; ``S-all``: one appearance model over
    every behavior's moves, scored on this behavior's)."""

    n: int
    counts: dict[str, int]
    chance: float
    models: dict[str, AdverbScore]


class AdverbSkipped(Reply, tag="skipped", tag_field="result"):
    """One behavior's adverb pair not learned: its moves, the words' counts, chance, why."""

    n: int
    counts: dict[str, int]
    chance: float
    why: str


class AdverbsLearned(Reply, tag="learned", tag_field="result"):
    """Moving behavior -> adverb pair -> learned or skipped."""

    behaviors: dict[MovingBehavior, dict[AdverbPair, AdverbLearned | AdverbSkipped]]


class LearnReply(Reply):
    """model: the model file written; soms: per type (``Type-I-sum``: Eq. 3.1 as printed,
    the ablation); svl: the SVM baseline's 5-fold accuracy; distance_accuracy: % of effects
    categorised right by each distance (5-fold); words: per ``<model>:<target>`` its
    figures (or why it was skipped); seconds: per stage; relative: per adjective pair and
    model (AS, P) the accuracy over pairs and on novel pairs (or why they were skipped);
    adverbs: per moving behavior and adverb pair (or why they were skipped); naming: per
    target (noun, each adjective pair) the model that names by default."""

    model: str
    run: str
    counts: Counts
    soms: dict[str, SomFigure]
    svl: FoldFigure
    best_som: str
    distance_accuracy: dict[str, float]
    words: dict[str, WordFigure | Skipped]
    seconds: dict[str, float]
    relative: RelativeLearned | Skipped
    adverbs: AdverbsLearned | Skipped
    naming: dict[str, NamingChoice] = {}


class Clusters(Reply):
    """The RGNG clusters of the effect prototypes' features (thesis 3.4.3): their number
    (chosen by MDL), the description length (bits) of each size tried, the centres in
    (|mean|, spread) and each one's symbol."""

    k: int
    mdl: dict[int, float]
    centres: list[list[float]]
    symbols: list[str]


class PrototypeTables(Reply):
    """The prototype strings as the thesis's tables print them: effect and noun -> table
    column -> symbols (Tables 4.2, 4.8); adjectives by A48 (adjective -> behavior -> the 8
    effects' symbols, Table 4.5) and by A8 (adjective -> the 8 symbols)."""

    effects: dict[str, dict[str, str]]
    clusters: Clusters
    nouns: dict[str, dict[str, str]]
    adjectives_a48: dict[str, dict[str, str]]
    adjectives_a8: dict[str, str]


class ConceptRecord(Reply):
    """One ``learn`` as the concept service keeps it beside its model (``file``) and serves
    it (``results``): the request's parameters, the run and its data hash, the reply, and
    the prototype tables."""

    file: str
    run: str
    data_hash: str
    seed: int
    trials: int
    epochs: int
    learned_at: float
    learned: LearnReply
    prototypes: PrototypeTables


class SomMap(Reply):
    """The best SOM map with language: its grid, each node's effect (its language weight)
    and how many instances it won."""

    rows: int
    cols: int
    labels: list[Effect]
    won: list[int]


class PrototypeScatter(Reply):
    """Every feature of every effect category in (mean, variance) with its symbol, and the
    RGNG nodes: the effect prototypes' figure."""

    means: list[float]
    variances: list[float]
    symbols: list[str]
    centres: list[list[float]]


class InstanceDistances(Reply):
    """Table 4.3's layout: one instance of a category (its member nearest the category's
    mean, left out of the exemplars), its distance under ``distance`` to each category."""

    category: str
    distance: str
    distances: list[float]


class CostRow(Reply):
    """Seconds per categorisation by each distance with ``members`` per category and
    ``features`` features (thesis 4.6, ``services/concept/costs.py``)."""

    members: int
    features: int
    categories: int
    d_mm: float
    d_pm: float
    d_e: float


class ConceptFigures(Reply):
    """What the report draws from a learned model itself: the SOM map, the prototypes'
    scatter, Table 4.3's distances (``categories`` their columns) and the cost curves."""

    best_som: str
    som: SomMap
    prototypes: PrototypeScatter
    categories: list[str]
    instances: list[InstanceDistances]
    costs: list[CostRow]
