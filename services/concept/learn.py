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

import contextlib
import dataclasses
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from bus_schema.concept import AdverbsLearned, RelativeLearned, Skipped, WordFigure
from bus_schema.sim import EFFECTS
from core import distances, parallel
from core.vocabulary import PAIR_OF, PAIRS
from services.concept import adverbs, prototypes, relative, som, verbs, words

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

    @classmethod
    def of_run(cls, items) -> Scale:
        """The scale over every before and after vector of a run's ``items``."""
        return cls.fit(np.vstack([np.vstack([i.before for i in items]),
                                  np.vstack([i.after for i in items])]))  # fmt: skip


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


#: The figures of a part not learned (an old model, or one learned before it existed).
NOT_LEARNED = Skipped(why="not learned")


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
    word_accuracy: dict[str, WordFigure | Skipped]  # model:target -> figure, or why not
    adjective_prototypes: dict[str, prototypes.Prototypes]
    noun_prototypes: prototypes.Prototypes
    counts: dict
    seed: int
    seconds: dict[str, float]
    relative_models: dict = dataclasses.field(default_factory=dict)  # pair -> model -> fit
    relative_accuracy: RelativeLearned | Skipped = NOT_LEARNED
    word_pose: dict = dataclasses.field(default_factory=dict)  # WORD_POSE -> the run's median
    adverb_models: dict = dataclasses.field(default_factory=dict)  # behavior -> pair -> fit
    adverb_accuracy: AdverbsLearned | Skipped = NOT_LEARNED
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
        if key not in seen and not item.truth.unseen:
            seen[key] = Instance(
                item.object,
                item.placement,
                np.asarray(item.before),
                item.truth.noun,
                item.truth.adjectives,
            )
    return list(seen.values())


#: the surface features' name stems (each a histogram and its statistics: one family)
@dataclasses.dataclass
class _Run:
    """What the stages of ``learn`` share: the run's interactions, scaled."""

    items: list
    names: list[str]
    scale: Scale
    effects: np.ndarray
    labels: np.ndarray
    presence: int
    folds: int
    seed: int
    progress: Callable[[str], None]
    seconds: dict[str, float] = dataclasses.field(default_factory=dict)

    @contextlib.contextmanager
    def stage(self, name: str, text: str | None = None):
        """Time a stage into ``seconds[name]``; say ``text`` as its progress."""
        if text:
            self.progress(text)
        started = time.perf_counter()
        yield
        self.seconds[name] = time.perf_counter() - started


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
    items = [i for i in items if not i.truth.unseen]
    if len(items) < 2 * folds:
        raise ValueError(
            f"{len(items)} interactions: too few to learn concepts from (`afford collect` more)"
        )
    scale = Scale.of_run(items)
    run = _Run(
        items=items, names=list(names), scale=scale,
        effects=np.array([scale.effect(i.effect) for i in items]),
        labels=np.array([i.label for i in items]), presence=names.index("presence"),
        folds=folds, seed=seed, progress=progress,
    )  # fmt: skip
    with run.stage("verbs", "verb categories (SOM types 0, I, II, III) and the SVL baseline"):
        soms, maps, best_som, svl = _verbs(run, trials, epochs)
    with run.stage("prototypes", "effect prototypes (RGNG) and distances"):
        chosen = maps[best_som]
        x = verbs.som_inputs(run.effects, run.labels, run.presence, language=True,
                             weights=verbs.family_weights(names))  # fmt: skip
        category = np.array(EFFECTS)[chosen.categories(x)]
        effect_protos = prototypes.build(run.effects, category, names, "effect", seed=seed)
        members = {c: run.effects[category == c] for c in effect_protos.categories}
        dist_acc = verbs.distance_accuracy(run.effects, run.labels, names, folds=folds, seed=seed)
    insts, pose = _instances(items, names, affordances)
    objects = np.array([i.object for i in insts])
    truthless = _truthless(objects, catalogue)
    with run.stage("adverbs"):
        adverb_models, adverb_acc = _adverbs(run, affordances, catalogue, truthless)
    with run.stage("words", "adjectives and nouns (A48, A8, appearance, both; A48 + manner)"):
        models, word_acc, adjective_protos, appearance, noun_protos, naming = _words(
            run, insts, adverb_models
        )
    with run.stage("relative"):
        relative_models, relative_acc = _relative(
            run, insts, appearance, objects, catalogue, truthless
        )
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
            "labels": {str(k): int((run.labels == k).sum()) for k in np.unique(run.labels)},
        },
        seed=seed,
        seconds=run.seconds,
        relative_models=relative_models,
        relative_accuracy=relative_acc,
        word_pose=pose,
        adverb_models=adverb_models,
        adverb_accuracy=adverb_acc,
        naming=naming,
    )


def _verbs(run: _Run, trials: int, epochs: int):
    """The SOM types (their maps on processes) beside the SVL baseline (LibSVM: threads)."""
    weights = verbs.family_weights(run.names)
    maps_jobs = verbs.verb_jobs(run.effects, run.labels, run.presence, weights,
                                trials=trials, epochs=epochs, seed=run.seed)  # fmt: skip
    with ThreadPoolExecutor(1) as side:  # the maps (Python loops) on processes, meanwhile
        maps_done = side.submit(parallel.run, maps_jobs, processes=True)
        svl_scores = parallel.run(verbs.svl_jobs(run.effects, run.labels, run.folds, run.seed))
        soms, maps = verbs.verb_results(
            maps_done.result(), run.effects, run.labels, run.presence, weights
        )
    best_som = max(("Type-I", "Type-II", "Type-III"), key=lambda k: soms[k]["accuracy"])
    svl = {"avg": 100 * float(np.mean(svl_scores)), "folds": [100 * s for s in svl_scores]}
    return soms, maps, best_som, svl


def _instances(items, names: list[str], affordances: Affordances):
    """The noun instances with their words' A48 and A8 (the object at the run's median
    perceived position: ``word_view``), and that position."""
    insts = instances_of(items)
    pose = {n: float(np.median([i.appearance[names.index(n)] for i in insts])) for n in WORD_POSE}
    a48s, a8s = affordances(np.array([word_view(i.appearance, names, pose) for i in insts]))
    for inst, a48, a8 in zip(insts, a48s, a8s, strict=True):
        inst.a48, inst.a8 = a48, a8
    return insts, pose


def _truthless(objects: np.ndarray, catalogue) -> str:
    """Why the tutors that need the objects' true sizes cannot run ("": they can)."""
    missing = sorted(set(objects) - set(catalogue or {}))
    if catalogue is None:
        return "no simulator answered with the objects' sizes"
    if missing:
        return f"no true size for {', '.join(missing[:3])}"
    return ""


def _adverbs(run: _Run, affordances: Affordances, catalogue, truthless: str):
    if truthless:  # the adverbs' tutor needs the objects' true sizes
        return {}, Skipped(why=truthless)
    run.progress("adverbs (how the moves went)")
    return adverbs.learn_run(
        run.items, affordances, run.scale, catalogue, folds=run.folds, seed=run.seed
    )


def _words(run: _Run, insts: list[Instance], adverb_models: dict):
    """The adjective and noun models, their accuracy, the adjective prototypes, the
    instances' appearance, the noun prototypes, and the naming model chosen per target."""
    extra = {}
    if adverb_models:  # past the thesis: do affordances with how things move name objects?
        a48 = np.array([i.a48 for i in insts])
        extra["A48M"] = np.hstack([a48, adverbs.manner(adverb_models, a48)])
    models, word_acc, adjective_protos, appearance, nouns = words.learn(
        insts, run.scale, folds=run.folds, seed=run.seed, extra=extra
    )
    naming = {}
    for target in ("noun", *PAIRS):
        picked, held = words.choose(word_acc, target)
        if picked is not None:
            naming[target] = {"model": picked, "held_out": held}
    noun_protos = prototypes.build(appearance, nouns, run.names, "noun", seed=run.seed)
    return models, word_acc, adjective_protos, appearance, noun_protos, naming


def _relative(run: _Run, insts, appearance, objects, catalogue, truthless: str):
    if truthless:
        return {}, Skipped(why=truthless)
    run.progress("relative adjectives (pairs of objects)")
    a48 = np.array([i.a48 for i in insts])
    return relative.learn(
        a48, appearance, list(run.names), objects, catalogue, folds=run.folds, seed=run.seed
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
