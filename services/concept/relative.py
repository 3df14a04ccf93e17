"""Relative adjectives from pairs of objects (thesis 5.1, Figure 5.1): "taller", "thinner",
"rounder" said of one object against another on the table.

Per adjective pair the learner answers "is object a more <second word> than object b"
(taller, thicker, rounder; its opposite is the complement). Its training pairs are two
noun instances of different objects; the ground truth is the tutor's, from the objects'
true geometry (``degree``): the height for short-tall, the narrowest horizontal extent for
thin-thick, round (1) or edgy (0) for edgy-round. A pair whose degrees differ by less than
``MARGIN`` (1 cm; for edgy-round: both edgy or both round) has no answer and is left out.

Two models, each a ranking model: logistic regression without an intercept on the
difference of the two objects' vectors (a pair and its swap get complementary answers),
C chosen by an inner 3-fold search on the training pairs alone:

- ``AS`` (the thesis's): the difference of the objects' affordance vectors (A48) and of
  their perceived position and size (``SPATIAL``);
- ``P`` (its baseline): the difference of their whole appearance (the perception layout
  scaled to [0, 1]).

Accuracy: 5-fold over pairs (objects recur between training and test pairs), and on
novel pairs: the objects split into 5 groups, a model trained on the pairs within four
and tested on the pairs within the fifth, so no test object was in any training pair.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from sklearn.linear_model import LogisticRegressionCV
from sklearn.model_selection import KFold, StratifiedKFold

from bus_schema.concept import RelativeFigure, RelativeLearned
from core import parallel
from core.parallel import delayed
from core.vocabulary import PAIRS

MARGIN = 0.01  # m: sizes closer than this are "as tall as each other"
SPATIAL = ("pos_x", "pos_y", "pos_z", "dim_x", "dim_y", "dim_z")
MODELS = ("AS", "P")
MAX_PAIRS = 3000  # training pairs drawn per adjective pair (each also swapped)


def degree(pair: str, shape: str, extents) -> float:
    """How much an object is the pair's second word (tall, thick, round), from its true
    geometry: the tutor's ground truth."""
    x, y, z = extents
    if pair == "short-tall":
        return float(z)
    if pair == "thin-thick":
        return float(min(x, y))
    if pair == "edgy-round":
        return 0.0 if shape == "box" else 1.0
    raise ValueError(f"no relative adjective for {pair!r}")


def margin(pair: str) -> float:
    return 0.5 if pair == "edgy-round" else MARGIN


@dataclasses.dataclass
class PairSet:
    """Pairs (i, j) of instance indices with their answer (1: i is more than j) and the
    objects they are of."""

    first: np.ndarray
    second: np.ndarray
    answer: np.ndarray
    objects: np.ndarray  # instance -> object name


def pairs(objects: np.ndarray, degrees: np.ndarray, pair: str, seed: int) -> PairSet:
    """Up to ``MAX_PAIRS`` seeded pairs of instances of different objects with an answer."""
    rng = np.random.default_rng(seed)
    n = len(objects)
    i, j = np.triu_indices(n, k=1)
    keep = (objects[i] != objects[j]) & (np.abs(degrees[i] - degrees[j]) >= margin(pair))
    i, j = i[keep], j[keep]
    if len(i) > MAX_PAIRS:
        pick = rng.choice(len(i), MAX_PAIRS, replace=False)
        i, j = i[pick], j[pick]
    swap = rng.random(len(i)) < 0.5  # either order, so both answers are as common
    i, j = np.where(swap, j, i), np.where(swap, i, j)
    return PairSet(i, j, (degrees[i] > degrees[j]).astype(int), objects)


def fit(x: np.ndarray, answer: np.ndarray, seed: int = 0) -> LogisticRegressionCV | None:
    """A ranking model on difference vectors ``x`` (each pair also swapped: -x, 1 - y);
    None when the pairs hold one answer only."""
    xs = np.vstack([x, -x])
    ys = np.concatenate([answer, 1 - answer])
    if len(set(ys)) < 2 or len(ys) < 6:
        return None
    model = LogisticRegressionCV(
        Cs=[0.01, 0.1, 1.0, 10.0, 100.0], cv=StratifiedKFold(3, shuffle=True, random_state=seed),
        fit_intercept=False, max_iter=2000, l1_ratios=(0.0,), scoring="accuracy",
        use_legacy_attributes=False,
    )  # fmt: skip
    return model.fit(xs, ys)


def more(model, x: np.ndarray) -> np.ndarray:
    """P(the first object is more than the second) for difference vectors ``x``."""
    return model.predict_proba(np.atleast_2d(x))[:, list(model.classes_).index(1)]


def accuracy(vectors: np.ndarray, ps: PairSet, *, folds: int, seed: int) -> RelativeFigure:
    """5-fold over pairs and on novel pairs (objects in 5 groups), in per cent."""
    x = vectors[ps.first] - vectors[ps.second]
    right = total = 0
    splitter = KFold(min(folds, len(x)), shuffle=True, random_state=seed)
    for train, test in splitter.split(x):
        model = fit(x[train], ps.answer[train], seed)
        if model is None:
            continue
        right += int(np.sum((more(model, x[test]) > 0.5) == ps.answer[test]))
        total += len(test)
    avg = 100 * right / total if total else None
    names = np.unique(ps.objects)
    groups = np.random.default_rng(seed).permutation(len(names)) % folds
    group_of = dict(zip(names.tolist(), groups.tolist(), strict=True))
    g1 = np.array([group_of[o] for o in ps.objects[ps.first]])
    g2 = np.array([group_of[o] for o in ps.objects[ps.second]])
    right = total = 0
    for g in range(folds):
        train = (g1 != g) & (g2 != g)
        test = (g1 == g) & (g2 == g)
        if not test.any():
            continue
        model = fit(x[train], ps.answer[train], seed)
        if model is None:
            continue
        right += int(np.sum((more(model, x[test]) > 0.5) == ps.answer[test]))
        total += int(test.sum())
    return RelativeFigure(
        pairs=float(len(ps.answer)),
        avg=avg,
        novel_pairs=100 * right / total if total else None,
        novel_tested=float(total),
    )


def inputs(a48: np.ndarray, appearance: np.ndarray, names: list[str]) -> dict[str, np.ndarray]:
    """Each model's per-instance vector: AS = A48 + the perceived position and size, P =
    the whole appearance (both scaled by the caller)."""
    spatial = appearance[:, [names.index(n) for n in SPATIAL]]
    return {"AS": np.hstack([a48, spatial]), "P": appearance}


def learn(
    a48: np.ndarray,
    appearance: np.ndarray,
    names: list[str],
    objects: np.ndarray,
    truth: dict[str, tuple[str, tuple[float, float, float]]],
    *,
    folds: int = 5,
    seed: int = 0,
) -> tuple[dict, RelativeLearned]:
    """Per adjective pair and model: the accuracy and the model fitted on all pairs.
    ``truth``: object name -> (shape, true extents), the tutor's."""
    vectors = inputs(a48, appearance, names)
    models: dict[str, dict] = {pair: {} for pair in PAIRS}
    results: dict[str, dict[str, RelativeFigure]] = {pair: {} for pair in PAIRS}
    jobs, keys = [], []
    for pair in PAIRS:
        degrees = np.array([degree(pair, *truth[o]) for o in objects])
        ps = pairs(objects, degrees, pair, seed)
        for name in MODELS:
            keys.append((pair, name))
            jobs.append(delayed(_one)(vectors[name], ps, folds, seed))
    done = parallel.run(jobs, processes=True)  # scikit-learn's logistic fits: Python-bound
    for (pair, name), (figures, fitted) in zip(keys, done, strict=True):
        results[pair][name], models[pair][name] = figures, fitted
    return models, RelativeLearned(pairs=results)


def _one(vectors: np.ndarray, ps: PairSet, folds: int, seed: int):
    """One model of one pair: its accuracy and its fit on every pair (a parallel job)."""
    x = vectors[ps.first] - vectors[ps.second]
    return accuracy(vectors, ps, folds=folds, seed=seed), fit(x, ps.answer, seed)
