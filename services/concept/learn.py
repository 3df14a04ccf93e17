"""Everything the concept service learns from a run, in one seeded pass (thesis 3.4-3.5).

From the store's interactions (objects perception saw) and the affordance predictors:

1. verb categories: the modified SOM, Types I, II, III with the language feature and
   Type-0 without it, the best of ``trials`` seeded maps each; the SVL baseline (one
   multi-class SVM with ReliefF on the effects, 5-fold);
2. effect prototypes (Table 4.2) from the categories of the best SOM with language;
3. distance accuracy: each effect instance categorised by d_mm, d_pm and d_e against
   prototypes built on the other folds (5-fold);
4. adjectives and nouns: A48/A8/S models (and AS, A48 + manner), their 5-fold accuracy
   (Table 4.4 and the noun figures), fitted on every instance for classifying new objects,
   and per target the naming model (``words.choose``: the first by objects never seen);
   adjective prototypes over A48 and A8 (Tables 4.5, 4.6) and noun prototypes over
   appearance (Table 4.8); learned after the adverbs, whose A48 models give the manner;
5. relative adjectives (5.1, ``relative``): taller / thicker / rounder of a pair of
   objects, when the caller gives the objects' true geometry (the tutor's);
6. adverbs (5.1, ``adverbs``): near/far, sliding/rolling, smoothly/jerkily of how a push
   or the pull moves an object, from the stored pose series (with the same true geometry).

The words' affordance vectors (A48, A8 of every noun instance, and of every object
classified or compared later) are those of the object put at one place: the run's median
perceived position (``WORD_POSE``, ``word_view``), its own size, shape and height kept. An
adjective or a noun says what an object is wherever it stands, while the affordance
predictors (rightly) say what it affords where it stands: with the perceived position in,
an instance's A48 told first whether the arms reach it (the predictors lean on pose and
size since the repeatable-interactions issue) and the words learned from it fell 5-7
points. (The thesis's objects stood in front of the robot.)

Features are scaled to [0, 1] by their range over the run (``Scale``), so effects lie in
[-1, 1]; the SOM sees continuous effects shifted to [0, 1] and weighted by feature family
(``family_weights``), and the presence change raw (a discrete feature).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from sklearn.model_selection import StratifiedKFold

from bus_schema.sim import EFFECTS
from core import distances, parallel, relief
from core.parallel import delayed
from core.vocabulary import PAIR_OF, PAIRS
from services.concept import adverbs, prototypes, relative, som, words

#: objects' features (N x F) -> their A48 (N x 48) and A8 (N x 8) affordance vectors
Affordances = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
WORD_POSE = ("pos_x", "pos_y")  # set to the run's median for the words' affordance vectors


@dataclasses.dataclass
class Scale:
    """Per-feature minimum and range over a run's before/after vectors."""

    lo: np.ndarray
    span: np.ndarray

    @classmethod
    def fit(cls, vectors: np.ndarray) -> Scale:
        lo, hi = vectors.min(axis=0), vectors.max(axis=0)
        span = hi - lo
        span[span == 0] = 1.0
        return cls(lo, span)

    def features(self, x: np.ndarray) -> np.ndarray:
        return (np.asarray(x) - self.lo) / self.span

    def effect(self, e: np.ndarray) -> np.ndarray:
        return np.asarray(e) / self.span


@dataclasses.dataclass
class Instance:
    """One noun instance: an object at one placement, seen before a behavior."""

    object: str
    placement: int
    appearance: np.ndarray
    noun: str
    adjectives: dict[str, str]
    a48: np.ndarray | None = None
    a8: np.ndarray | None = None


@dataclasses.dataclass
class ConceptModel:
    names: list[str]
    scale: Scale
    soms: dict  # "Type-I" ... -> {"accuracy", "effect_only", "trials"}
    svl: dict
    best_som: str
    som_map: som.SOM
    effect_prototypes: prototypes.Prototypes
    members: dict[str, np.ndarray]  # effect category -> scaled effect vectors
    distance_accuracy: dict[str, float]
    word_models: dict[str, object]  # model name (+ pair) -> fitted SVM
    word_accuracy: dict[str, dict]
    adjective_prototypes: dict[str, prototypes.Prototypes]
    noun_prototypes: prototypes.Prototypes
    counts: dict
    seed: int
    seconds: dict[str, float]
    relative_models: dict = dataclasses.field(default_factory=dict)  # pair -> model -> fit
    relative_accuracy: dict = dataclasses.field(default_factory=dict)
    word_pose: dict = dataclasses.field(default_factory=dict)  # WORD_POSE -> the run's median
    adverb_models: dict = dataclasses.field(default_factory=dict)  # behavior -> pair -> fit
    adverb_accuracy: dict = dataclasses.field(default_factory=dict)
    #: target (noun, each pair) -> {"model": the naming model, "held_out": its honest figure}
    naming: dict = dataclasses.field(default_factory=dict)

    def categorise(self, effect: np.ndarray, distance: str) -> tuple[str, dict[str, float]]:
        """The effect category of a raw effect vector under ``distance``."""
        f = self.scale.effect(effect)
        p = self.effect_prototypes
        members = [self.members[c] for c in p.categories]
        k, d = distances.nearest(f, distance, p.means, p.variances, p.symbols != "*", members)
        return p.categories[k], dict(zip(p.categories, d.tolist(), strict=True))


def word_view(features: np.ndarray, names: list[str], pose: dict[str, float]) -> np.ndarray:
    """``features`` with the ``pose`` columns set (the object put at the words' place)."""
    out = np.array(features, dtype=float)
    for name, value in pose.items():
        out[names.index(name)] = value
    return out


def instances_of(items) -> list[Instance]:
    """One instance per (object, placement): the first behavior's before-snapshot."""
    seen: dict[tuple[str, int], Instance] = {}
    for item in items:
        key = (item.object, item.placement)
        if key not in seen and not item.truth.get("unseen"):
            seen[key] = Instance(
                item.object,
                item.placement,
                np.asarray(item.before),
                item.truth.get("noun", ""),
                item.truth.get("adjectives", {}),
            )
    return list(seen.values())


#: the surface features' name stems (each a histogram and its statistics: one family)
SURFACES = ("azimuth", "zenith", "curv_min", "curv_max", "shape_index")


def family(name: str) -> str:
    """A feature's family: its surface (``SURFACES``: 20 bins and 5 statistics), ``pos``
    (x, y, z), ``dim`` (x, y, z), or the feature itself (theta, presence)."""
    for stem in (*SURFACES, "pos", "dim"):
        if name.startswith(stem + "_"):
            return stem
    return name


def family_weights(names: list[str]) -> np.ndarray:
    """The effect features' weights in every SOM (METHOD.md's reading: one stated rule for
    all types): a feature of a family of k features weighs 1/sqrt(k), so each family has
    the same squared length whatever its size, and the 125 surface slots do not drown the
    3 position changes the effect words are about. Chosen on synthetic effects (the
    labels in a few position slots, noise in the surfaces; tests/unit/test_concept.py)
    before the run's accuracy was looked at: of none, 1/k and 1/sqrt(k) it gave the best
    Type-0 maps of every kind on the harder set."""
    sizes: dict[str, int] = {}
    for name in names:
        sizes[family(name)] = sizes.get(family(name), 0) + 1
    return np.array([1.0 / np.sqrt(sizes[family(n)]) for n in names])


def som_inputs(
    effects: np.ndarray,
    labels: np.ndarray,
    presence: int,
    language: bool,
    weights: np.ndarray | None = None,
):
    """SOM input rows: continuous effects shifted to [0, 1] and weighted (``weights``, one
    per feature; ``family_weights``), the presence change raw, and the label index last
    when ``language``."""
    x = (effects + 1.0) / 2.0
    if weights is not None:
        x = x * weights
    x[:, presence] = effects[:, presence]
    if language:
        x = np.column_stack([x, [EFFECTS.index(lab) for lab in labels]])
    return x


def verb_jobs(
    effects, labels, presence: int, weights, *, trials: int, epochs: int, seed: int
) -> list:
    """The SOM jobs: Types I-III with the language feature, then the same maps without it
    (Type-0), then the ablation (Type-I as printed, with language), the best of ``trials``
    seeded maps each."""
    truth = np.array([EFFECTS.index(lab) for lab in labels])
    jobs = []
    for language, kinds in ((True, som.KINDS), (False, som.KINDS), (True, som.ABLATIONS)):
        x = som_inputs(effects, labels, presence, language=language, weights=weights)
        for kind in kinds:
            jobs.append(delayed(som.best_of_trials)(
                kind, x, truth, n_labels=len(EFFECTS), discrete=(presence,), language=language,
                trials=trials, epochs=epochs, seed=seed,
            ))  # fmt: skip
    return jobs


def verb_results(results: list, effects, labels, presence: int, weights):
    """The SOM figures per type and the best map of each type with language, from the
    results of ``verb_jobs`` (in its order)."""
    truth = np.array([EFFECTS.index(lab) for lab in labels])
    out, maps = {}, {}
    x = som_inputs(effects, labels, presence, language=True, weights=weights)
    kinds = som.KINDS + som.ABLATIONS
    with_language = [*results[:3], *results[6:]]
    for kind, (best, score, scores) in zip(kinds, with_language, strict=True):
        out[f"Type-{kind}"] = {
            "accuracy": 100 * score,
            "effect_only": 100 * som.accuracy(best, x, truth, use_language=False),
            "trials": [100 * s for s in scores],
        }
        maps[f"Type-{kind}"] = best
    type0 = zip(som.KINDS, results[3:6], strict=True)
    score, kind, scores = max((score, kind, scores) for kind, (_, score, scores) in type0)
    out["Type-0"] = {"accuracy": 100 * score, "kind": kind, "trials": [100 * s for s in scores]}
    return out, maps


def svl_jobs(effects, labels, folds: int, seed: int) -> list:
    """SVL (thesis 3.5): ReliefF on the effects -> the features of weight > 0 -> one
    multi-class SVM, C and gamma by an inner search; one job per stratified fold, each
    its fold's accuracy. Predictions only, so no probability calibration."""
    labels = np.asarray(labels)
    splitter = StratifiedKFold(folds, shuffle=True, random_state=seed)
    return [delayed(_svl_fold)(effects, labels, train, test, seed)
            for train, test in splitter.split(effects, labels)]  # fmt: skip


def _svl_fold(effects, labels, train, test, seed: int) -> float:
    selected = relief.selection(effects[train], labels[train])
    x = effects[train][:, selected]
    predicted = words.predict_fold(x, labels[train], effects[test][:, selected], seed)
    return float(np.mean(predicted == labels[test]))


def distance_accuracy(effects, labels, names, *, folds: int, seed: int) -> dict[str, float]:
    """5-fold accuracy of categorising effects by each distance (prototypes from the other
    folds; d_e's exemplars are the other folds' instances). In this process: as parallel
    jobs the folds took twice as long (3.6-3.8 s against 6.4-7.7 on run B)."""
    labels = np.asarray(labels)
    splitter = StratifiedKFold(folds, shuffle=True, random_state=seed)
    each = [_distance_fold(effects, labels, names, train, test, seed)
            for train, test in splitter.split(effects, labels)]  # fmt: skip
    right = {k: sum(fold[k] for fold in each) for k in distances.DISTANCES}
    return {k: 100 * v / len(labels) for k, v in right.items()}


def _distance_fold(effects, labels, names, train, test, seed: int) -> dict[str, int]:
    p = prototypes.build(effects[train], labels[train], names, "effect", seed=seed)
    members = [effects[train][labels[train] == c] for c in p.categories]
    mask = p.symbols != "*"
    right = {k: 0 for k in distances.DISTANCES}
    for i in test:
        for kind in distances.DISTANCES:
            k, _ = distances.nearest(effects[i], kind, p.means, p.variances, mask, members)
            right[kind] += int(p.categories[k] == labels[i])
    return right


def learn(
    items,
    names: list[str],
    affordances: Affordances,
    *,
    seed: int = 0,
    trials: int = 3,
    epochs: int = 10,
    folds: int = 5,
    progress: Callable[[str], None] = lambda _: None,
    catalogue: dict[str, tuple[str, tuple[float, float, float]]] | None = None,
) -> ConceptModel:
    """The whole pass over a run's ``items`` (interactions); see the module docstring.
    ``catalogue``: object name -> (shape, true extents) for the relative adjectives' tutor
    (none: they are skipped, and the results say why)."""
    seconds: dict[str, float] = {}
    items = [i for i in items if not i.truth.get("unseen")]
    if len(items) < 2 * folds:
        raise ValueError(
            f"{len(items)} interactions: too few to learn concepts from (`afford collect` more)"
        )
    scale = Scale.fit(np.vstack([np.vstack([i.before for i in items]),
                                 np.vstack([i.after for i in items])]))  # fmt: skip
    effects = np.array([scale.effect(i.effect) for i in items])
    labels = np.array([i.label for i in items])
    presence = names.index("presence")

    started = time.perf_counter()
    progress("verb categories (SOM types 0, I, II, III) and the SVL baseline")
    weights = family_weights(names)
    maps_jobs = verb_jobs(
        effects, labels, presence, weights, trials=trials, epochs=epochs, seed=seed
    )
    with ThreadPoolExecutor(1) as side:  # the maps (Python loops) on processes, meanwhile
        maps_done = side.submit(parallel.run, maps_jobs, processes=True)
        svl_scores = parallel.run(svl_jobs(effects, labels, folds, seed))  # LibSVM: threads
        soms, maps = verb_results(maps_done.result(), effects, labels, presence, weights)
    best_som = max(("Type-I", "Type-II", "Type-III"), key=lambda k: soms[k]["accuracy"])
    svl = {"avg": 100 * float(np.mean(svl_scores)), "folds": [100 * s for s in svl_scores]}
    seconds["verbs"] = time.perf_counter() - started

    started = time.perf_counter()
    progress("effect prototypes (RGNG) and distances")
    chosen = maps[best_som]
    x = som_inputs(effects, labels, presence, language=True, weights=weights)
    category = np.array(EFFECTS)[chosen.categories(x)]
    effect_protos = prototypes.build(effects, category, names, "effect", seed=seed)
    members = {c: effects[category == c] for c in effect_protos.categories}
    dist_acc = distance_accuracy(effects, labels, names, folds=folds, seed=seed)
    seconds["prototypes"] = time.perf_counter() - started

    insts = instances_of(items)
    pose = {n: float(np.median([i.appearance[names.index(n)] for i in insts])) for n in WORD_POSE}
    a48s, a8s = affordances(np.array([word_view(i.appearance, names, pose) for i in insts]))
    for inst, a48, a8 in zip(insts, a48s, a8s, strict=True):
        inst.a48, inst.a8 = a48, a8
    objects = np.array([i.object for i in insts])
    missing = sorted(set(objects) - set(catalogue or {}))
    if catalogue is None:
        truthless = "no simulator answered with the objects' sizes"
    elif missing:
        truthless = f"no true size for {', '.join(missing[:3])}"
    else:
        truthless = ""

    started = time.perf_counter()
    adverb_models: dict = {}
    if truthless:  # the adverbs' tutor needs the objects' true sizes
        adverb_acc: dict = {"skipped": truthless}
    else:
        progress("adverbs (how the moves went)")
        adverb_models, adverb_acc = adverbs.learn_run(
            items, affordances, scale, catalogue, folds=folds, seed=seed
        )
    seconds["adverbs"] = time.perf_counter() - started

    started = time.perf_counter()
    progress("adjectives and nouns (A48, A8, appearance, both; A48 + manner)")
    extra = {}
    if adverb_models:  # past the thesis: do affordances with how things move name objects?
        a48 = np.array([i.a48 for i in insts])
        extra["A48M"] = np.hstack([a48, adverbs.manner(adverb_models, a48)])
    models, word_acc, adjective_protos, appearance, nouns = words.learn(
        insts, scale, folds=folds, seed=seed, extra=extra
    )
    naming = {}
    for target in ("noun", *PAIRS):
        picked, held = words.choose(word_acc, target)
        if picked is not None:
            naming[target] = {"model": picked, "held_out": held}
    noun_protos = prototypes.build(appearance, nouns, names, "noun", seed=seed)
    seconds["words"] = time.perf_counter() - started

    started = time.perf_counter()
    relative_models: dict = {}
    if truthless:
        relative_acc: dict = {"skipped": truthless}
    else:
        progress("relative adjectives (pairs of objects)")
        a48 = np.array([i.a48 for i in insts])
        relative_models, relative_acc = relative.learn(
            a48, appearance, list(names), objects, catalogue, folds=folds, seed=seed
        )
    seconds["relative"] = time.perf_counter() - started
    return ConceptModel(
        names=list(names),
        scale=scale,
        soms=soms,
        svl=svl,
        best_som=best_som,
        som_map=chosen,
        effect_prototypes=effect_protos,
        members=members,
        distance_accuracy=dist_acc,
        word_models=models,
        word_accuracy=word_acc,
        adjective_prototypes=adjective_protos,
        noun_prototypes=noun_protos,
        counts={
            "interactions": len(items),
            "instances": len(insts),
            "labels": {str(k): int((labels == k).sum()) for k in np.unique(labels)},
        },
        seed=seed,
        seconds=seconds,
        relative_models=relative_models,
        relative_accuracy=relative_acc,
        word_pose=pose,
        adverb_models=adverb_models,
        adverb_accuracy=adverb_acc,
        naming=naming,
    )


def compare(model: ConceptModel, a: tuple[np.ndarray, np.ndarray], b: tuple, adjective: str):
    """P(object a is more ``adjective`` than object b) by each relative model; ``a`` and
    ``b`` are (features, A48). None where the pair's models were not learned."""
    pair = PAIR_OF.get(adjective)
    if pair not in model.relative_models:
        return None
    va, vb = (relative.inputs(np.atleast_2d(a48), np.atleast_2d(model.scale.features(f)),
                              model.names) for f, a48 in (a, b))  # fmt: skip
    out = {}
    for name, fitted in model.relative_models[pair].items():
        if fitted is None:
            continue
        p = float(relative.more(fitted, va[name] - vb[name])[0])
        out[name] = p if adjective == pair.split("-")[1] else 1.0 - p
    return out


def classify(model: ConceptModel, features: np.ndarray, a48: np.ndarray, a8: np.ndarray):
    """Noun and adjectives of one object, by every model, with confidences. With several
    views (``features``, ``a48``, ``a8`` each one row per view: snapshots of one object that
    did not move between them), each model's probabilities are the mean over the views."""
    features, a48, a8 = np.atleast_2d(features), np.atleast_2d(a48), np.atleast_2d(a8)
    inputs = {"A48": a48, "A8": a8, "S": model.scale.features(features)}
    inputs["AS"] = np.hstack([a48, inputs["S"]])
    out: dict[str, dict] = {}
    for key, svm in model.word_models.items():
        name, target = key.split(":")
        source = "S" if name in ("SAL", "SNL") else name.split("-")[0]
        if source == "A48M" and "A48M" not in inputs:
            inputs["A48M"] = np.hstack([a48, adverbs.manner(model.adverb_models, a48)])
        proba = svm.predict_proba(inputs[source]).mean(axis=0)
        classes = [str(c) for c in svm.classes_]
        k = int(np.argmax(proba))
        out.setdefault(target, {})[name] = {
            "label": classes[k], "confidence": float(proba[k]),
            "probabilities": dict(zip(classes, proba.tolist(), strict=True)),
        }  # fmt: skip
    return out
