"""ReliefF feature weights (Kononenko 1994; thesis 3.3 selects the features of weight > 0).

The same weights as scikit-rebate's ``ReliefF`` (its definitions, quirks included, checked
against it in ``tests/unit/test_core.py``), computed with whole-array numpy instead of one
Python call per instance and feature: on 2,000 effects x 135 features skrebate took 20 s,
this takes well under one (``benchmarks/bench_learn.py``), which is what lets the SVL
baseline run ReliefF inside each of its folds.

skrebate's definitions, followed here:
- a feature with at most ``categorical_threshold`` distinct values is categorical (difference
  0 or 1), any other is continuous (|a - b| / its range); with both kinds present ("mixed"),
  a continuous difference larger than the feature's standard deviation counts as 1;
- the distance between instances: Manhattan over the range-scaled continuous features,
  plus, when mixed, the share of categorical features that differ times the feature count;
- neighbours: the ``n_neighbors`` nearest of the instance's own class (hits) and of every
  other class (misses), in the order of a full sort of its distances;
- per instance and feature, hits subtract their mean difference; with two classes the
  misses add theirs; with more, each miss class's summed difference is weighted by its share
  of the misses found times the number of other classes, over the misses found; every
  instance's contribution is divided by the instance count.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import cdist

CATEGORICAL_THRESHOLD = 10
MULTICLASS_THRESHOLD = 10


def _differences(x: np.ndarray, a: np.ndarray, b: np.ndarray, kind: dict) -> np.ndarray:
    """Per-feature differences of instance rows ``a`` and ``b`` (pairs), skrebate's rule."""
    raw = np.abs(x[a] - x[b])
    cont, cat = kind["continuous"], ~kind["continuous"]
    out = np.empty_like(raw)
    out[:, cat] = raw[:, cat] > 0
    scaled = raw[:, cont] / kind["range"][cont]
    if kind["mixed"]:
        scaled = np.where(raw[:, cont] > kind["std"][cont], 1.0, scaled)
    out[:, cont] = scaled
    return out


def relieff(
    x: np.ndarray,
    y: np.ndarray,
    n_neighbors: int = 10,
    categorical_threshold: int = CATEGORICAL_THRESHOLD,
) -> np.ndarray:
    """ReliefF weight of every column of ``x`` (N x F, no NaN) for the labels ``y``."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y)
    if x.ndim != 2 or len(x) != len(y):
        raise ValueError(f"x must be N x F with N = len(y); got {x.shape} and {len(y)} labels")
    if not np.isfinite(x).all():
        raise ValueError("x holds NaN or infinite values")
    labels, yi = np.unique(y, return_inverse=True)
    if len(labels) < 2:
        raise ValueError("all labels are of the same class")
    if len(labels) > MULTICLASS_THRESHOLD:
        raise ValueError(f"{len(labels)} classes: more than ReliefF's multiclass limit here")
    n, f = x.shape
    distinct = np.array([len(np.unique(x[:, j])) for j in range(f)])
    continuous = distinct > categorical_threshold
    lo, hi = x.min(axis=0), x.max(axis=0)
    kind = {
        "continuous": continuous,
        "mixed": bool(continuous.any() and (~continuous).any()),
        "range": np.where(continuous, hi - lo, 1.0),
        "std": x.std(axis=0),
    }
    scaled = (x[:, continuous] - lo[continuous]) / kind["range"][continuous]
    distance = cdist(scaled, scaled, "cityblock") if continuous.any() else np.zeros((n, n))
    if kind["mixed"] or not continuous.any():
        cat = x[:, ~continuous]
        hamming = cdist(cat, cat, "hamming")
        distance = distance + (hamming * f if kind["mixed"] else hamming)
    np.fill_diagonal(distance, np.inf)  # an instance is never its own neighbour
    order = np.argsort(distance, axis=1)
    sorted_labels = yi[order]
    sums = np.zeros((len(labels), n, f))  # per class: summed differences to its neighbours
    counts = np.zeros((len(labels), n))
    for c in range(len(labels)):
        mine = sorted_labels == c
        mine &= order != np.arange(n)[:, None]  # the instance itself (sorted last) is out
        taken = mine & (np.cumsum(mine, axis=1) <= n_neighbors)
        rows, cols = np.nonzero(taken)  # row-major: each instance's neighbours together
        diffs = _differences(x, rows, order[rows, cols], kind)
        if len(rows):  # np.add.at's sums, in its order, one neighbour rank at a time
            starts = np.flatnonzero(np.r_[True, rows[1:] != rows[:-1]])
            rank = np.arange(len(rows)) - np.repeat(starts, np.diff(np.r_[starts, len(rows)]))
            for k in range(int(rank.max()) + 1):
                at = rank == k  # at most one row of each instance: a plain indexed add
                sums[c][rows[at]] += diffs[at]
        counts[c] = np.bincount(rows, minlength=n)
    own = np.arange(n)
    hit_sum, hit_count = sums[yi, own], counts[yi, own]
    miss_counts = counts.copy()
    miss_counts[yi, own] = 0
    miss_total = miss_counts.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        hits = np.where(hit_count[:, None] > 0, -hit_sum / hit_count[:, None], 0.0)
        if len(labels) == 2:
            miss_sum = sums[1 - yi, own]
            misses = np.where(miss_total[:, None] > 0, miss_sum / miss_total[:, None], 0.0)
        else:
            share = miss_counts / np.where(miss_total > 0, miss_total, 1.0)  # C x N
            weighted = (sums * share[:, :, None]).sum(axis=0) * (len(labels) - 1)
            misses = np.where(miss_total[:, None] > 0, weighted / miss_total[:, None], 0.0)
    return (hits + misses).sum(axis=0) / n


def ranking(x: np.ndarray, y: np.ndarray, n_neighbors: int = 10) -> np.ndarray:
    """Indices of the features whose ReliefF weight is > 0, the heaviest first (all the
    varying ones if none is); constant features are never ranked."""
    x = np.asarray(x, dtype=float)
    varying = np.flatnonzero(x.std(axis=0) > 0)
    weights = relieff(x[:, varying], y, min(n_neighbors, len(x) - 1))
    order = np.argsort(-weights, kind="stable")
    chosen = varying[order[weights[order] > 0]]
    return chosen if chosen.size else varying


def selection(x: np.ndarray, y: np.ndarray, n_neighbors: int = 10) -> np.ndarray:
    """Indices of the features whose ReliefF weight is > 0 (thesis 3.3), in index order."""
    return np.sort(ranking(x, y, n_neighbors))
