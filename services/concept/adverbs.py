"""Adverbs (thesis 5.1): how an object will move if a behavior moves it, learned the way
the adjectives are ("if I push the ball left, it rolls far and smoothly").

Per moving behavior (the pushes and the pull) and adverb pair (``core.motion.PAIRS``), the
examples are that behavior's interactions the effect tutor called a move; the word is the
adverb tutor's (``core.motion.adverbs``: from the stored pose series and the object's true
height, the simulator's ground truth, as every label). What a learner sees is what
perception saw before the behavior, in two models as for the adjectives:

- ``A48``: the object's affordance vector where it stands (each behavior's 8 effect
  probabilities, from the affordance predictors);
- ``S``: its whole appearance (the perception layout scaled to [0, 1]).

Each an SVM as ``words`` (standardised, C and gamma by an inner search); accuracy by
stratified 5-fold CV and by object (no object in both training and test folds), beside two
baselines: chance (always saying the behavior's commoner word) and ``S-all``, the
appearance alone without the behavior: one SVM per pair over every moving behavior's
moves, cross-validated the same two ways and scored on each behavior's moves. A learner
that knows what it will do should beat one that only knows what it sees. A pair whose
rarer word has fewer than ``RARE_MIN`` examples for a behavior is not learned there (the
results say so); with fewer than ``folds`` some test folds hold none of it (a small
preset's figures are rough).
"""

from __future__ import annotations

import warnings
from collections import Counter

import numpy as np
from sklearn.model_selection import GroupKFold, StratifiedKFold

from bus_schema.concept import AdverbLearned, AdverbScore, AdverbSkipped, AdverbsLearned, Skipped
from core import motion, parallel
from core.parallel import delayed
from services.concept import words

MOVING = motion.MOVING
SOURCES = ("A48", "S")
BASELINE = "S-all"  # the appearance alone, one model for every behavior
RARE_MIN = 2  # examples of a pair's rarer word a behavior needs for the pair to be learned


def examples(items, catalogue: dict) -> list[tuple[int, dict[str, str]]]:
    """(index into ``items``, the tutor's adverbs) of every move by a moving behavior.
    ``catalogue``: object name -> (shape, true extents); an object of no known height (a
    mesh) has no rolling radius, and its moves are left out."""
    out = []
    for k, item in enumerate(items):
        if item.behavior not in MOVING or item.label not in motion.MOVES:
            continue
        radius = float(catalogue[item.object][1][2]) / 2
        if radius <= 0 or len(item.samples) < 2:
            continue
        out.append((k, motion.adverbs(motion.motion(item.samples), radius)))
    return out


def _pooled(x, y, groups, folds: int, seed: int, how: str) -> np.ndarray:
    """Cross-validated predictions of one model over every row, ``how`` "avg" (stratified)
    or "by_object" (a parallel job each: they are the pass's largest)."""
    folds = min(folds, len(y))  # the caller has 2 objects or more, so 2 rows or more
    if how == "avg":
        split = StratifiedKFold(folds, shuffle=True, random_state=seed).split(x, y)
    else:
        split = GroupKFold(min(folds, len(set(groups)))).split(x, y, groups)
    said = np.empty(len(y), dtype=object)
    with warnings.catch_warnings():  # a rare word in fewer rows than folds (a preset)
        warnings.simplefilter("ignore", UserWarning)
        split = list(split)
    for train, test in split:
        if len(set(y[train])) < 2:
            said[test] = y[train][0]
            continue
        said[test] = words.predict_fold(x[train], y[train], x[test], seed)
    return said


def learn(
    items, found: list, inputs: dict[str, np.ndarray], *, folds: int = 5, seed: int = 0
) -> tuple[dict, AdverbsLearned]:
    """Per behavior and pair: the fitted models (source -> SVM) and the figures (the words'
    counts, chance, and per source its stratified and by-object accuracy, %; or why the
    pair was not learned there).
    ``found``: ``examples(items, ...)``; ``inputs``: source -> one row per item (A48 where
    the object stood; scaled appearance; rows of items that are no example are unread)."""
    models: dict[str, dict] = {}
    counted: dict[str, dict[str, tuple[int, dict[str, int], float]]] = {}  # n, counts, chance
    skipped: dict[tuple[str, str], str] = {}  # (behavior, pair) -> why
    scores: dict[tuple[str, str], dict[str, AdverbScore]] = {}  # ... -> source -> score
    jobs, keys = [], []
    # the baseline's jobs first: the largest (every behavior's moves), so the cores end together
    every = np.array([k for k, _ in found])
    every_object = np.array([items[k].object for k in every])
    of = np.array([items[k].behavior for k in every])
    pooled = {pair: np.array([said[pair] for _, said in found]) for pair in motion.PAIRS}
    for pair in motion.PAIRS if len(set(every_object)) > 1 else ():  # by-object folds need 2
        for how in ("avg", "by_object"):
            keys.append((None, pair, how))
            jobs.append(
                delayed(_pooled)(inputs["S"][every], pooled[pair], every_object, folds, seed, how)
            )
    for behavior in MOVING:
        rows = [(k, said) for k, said in found if items[k].behavior == behavior]
        counted[behavior], models[behavior] = {}, {}
        if not rows:
            continue
        index = np.array([k for k, _ in rows])
        groups = np.array([items[k].object for k in index])
        for pair in motion.PAIRS:
            y = np.array([said[pair] for _, said in rows])
            counts = Counter(y.tolist())
            chance = 100 * max(counts.values()) / len(y)
            counted[behavior][pair] = (len(y), dict(counts), chance)
            scores[behavior, pair] = {}
            if len(counts) < 2 or min(counts.values()) < RARE_MIN:
                rarer = min(counts.values()) if len(counts) > 1 else 0
                why = f"{rarer} examples of the rarer word (fewer than {RARE_MIN})"
                skipped[behavior, pair] = why
                continue
            if len(set(groups)) < 2:
                skipped[behavior, pair] = "the moves of one object only (no by-object folds)"
                continue
            for source in SOURCES:
                keys.append((behavior, pair, source))
                jobs.append(delayed(words.model)(inputs[source][index], y, groups, folds, seed))
    baseline: dict[tuple[str, str], dict[str, float]] = {}  # (behavior, pair) -> how -> %
    for (behavior, pair, source), out in zip(keys, parallel.run(jobs), strict=True):
        if behavior is None:  # the baseline (``source``: how): scored on each behavior's moves
            y = pooled[pair]
            for b, pairs in counted.items():
                if pair in pairs and (b, pair) not in skipped:
                    mine = of == b
                    score = 100 * float(np.mean(out[mine] == y[mine]))
                    baseline.setdefault((b, pair), {})[source] = score
            continue
        stratified, grouped, fitted = out
        scores[behavior, pair][source] = AdverbScore(
            avg=100 * float(np.mean(stratified)), by_object=100 * float(np.mean(grouped))
        )
        models[behavior].setdefault(pair, {})[source] = fitted
    for key, how in baseline.items():
        scores[key][BASELINE] = AdverbScore(**how)
    figures = {
        b: {
            pair: AdverbSkipped(n=n, counts=c, chance=chance, why=skipped[b, pair])
            if (b, pair) in skipped
            else AdverbLearned(n=n, counts=c, chance=chance, models=scores[b, pair])
            for pair, (n, c, chance) in pairs.items()
        }
        for b, pairs in counted.items()
    }
    return models, AdverbsLearned(behaviors=figures)


def learn_run(items, affordances, scale, catalogue: dict, *, folds: int, seed: int):
    """The adverb models and figures of a run's ``items``: each move's A48 where the object
    stood (``affordances``: rows of features -> their A48 and A8) and its appearance scaled
    by ``scale`` (the concept learner's)."""
    found = examples(items, catalogue)
    if not found:
        return {}, Skipped(why="no behavior moved an object in this run")
    moves = [k for k, _ in found]
    vectors = affordances(np.array([items[k].before for k in moves]))[0]
    a48 = np.zeros((len(items), vectors.shape[1]))
    a48[moves] = vectors
    appearance = np.zeros((len(items), len(items[moves[0]].before)))
    appearance[moves] = [scale.features(items[k].before) for k in moves]
    return learn(items, found, {"A48": a48, "S": appearance}, folds=folds, seed=seed)


def how_it_moves(models: dict, behavior: str, features, a48, scale) -> dict[str, dict] | None:
    """Per adverb pair, each model's word for how ``behavior`` would move the object of
    ``features`` (A48 where it stands). None when no adverbs were learned."""
    if not models:
        return None
    return predict(models, behavior, {"A48": np.asarray(a48), "S": scale.features(features)})


def predict(models: dict, behavior: str, inputs: dict[str, np.ndarray]) -> dict[str, dict]:
    """Per pair, each source's word and its confidence for one object (``inputs``: source
    -> its vector). Empty where nothing was learned for ``behavior``."""
    out: dict[str, dict] = {}
    for pair, fitted in models.get(behavior, {}).items():
        for source, svm in fitted.items():
            label, confidence, proba = words.predict(svm, inputs[source])
            out.setdefault(pair, {})[source] = {
                "label": label, "confidence": confidence, "probabilities": proba
            }  # fmt: skip
    return out


def manner(models: dict, a48: np.ndarray) -> np.ndarray:
    """How each moving behavior would move each object, as numbers: per behavior and adverb
    pair (``MOVING`` x ``motion.PAIRS`` order), the A48 model's probability of the pair's
    first word (near, sliding, smoothly); 0.5 where that pair was not learned. ``a48``: N x
    48, the objects' affordance vectors."""
    a48 = np.atleast_2d(a48)
    columns = []
    for behavior in MOVING:
        for pair in motion.PAIRS:
            fitted = models.get(behavior, {}).get(pair, {}).get("A48")
            if fitted is None:
                columns.append(np.full(len(a48), 0.5))
                continue
            first = list(map(str, fitted.classes_)).index(motion.WORDS[pair][0])
            columns.append(fitted.predict_proba(a48)[:, first])
    return np.column_stack(columns)
