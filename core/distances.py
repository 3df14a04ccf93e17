"""Distances between an effect instance and the effect categories (thesis 3.5, 4.6).

- d_pm, pure Mahalanobis: the Gaussian distance of ``f`` to category j over every feature,
  sum_k [(f_k - mu_jk)^2 / s_jk + log s_jk] (twice the negative log-likelihood, constants
  dropped);
- d_mm, modified Mahalanobis: the same over the features NOT marked '*' in category j's
  prototype string; on a '*' feature the category says nothing, so that feature is scored
  under the ``background`` (every category's members pooled) instead of being dropped;
- d_e, Euclidean exemplar distance: min over the members f' of category j of ||f - f'||.

Why not the thesis's bare sum of squared z-scores: it ranks categories fairly only when
every category is compared on the same features with variances of the same size. Summed
over each category's own consistent features, a category with many '*' features had fewer
terms and attracted effects that were not its own; and a category that varies a lot (a
knocked object) scored small z-scores on everything. The log-variance term is what makes a
diagonal Gaussian's distance comparable across categories (the quadratic discriminant);
scoring the '*' features under one shared background gives every category the same number
of terms. With one category and every feature consistent the ranking is the thesis's.

S_j is diagonal (a full covariance of 133 features is singular with the few members a
category has), floored at ``VARIANCE_FLOOR`` in the concept model's units (features scaled
to [0, 1] by their range over the run): a feature that never varied inside a category (a
constant 0) still counts, heavily, when an instance differs on it. Callers in other units
pass ``floor`` in theirs (the planner: ``VARIANCE_FLOOR * span**2`` in raw units).
Prototype distances cost O(N |E|) for N features and |E| categories; the exemplar
distance O(N sum_j |E_j|): it visits every stored member.
"""

from __future__ import annotations

import numpy as np

DISTANCES = ("d_mm", "d_pm", "d_e")
VARIANCE_FLOOR = 1e-4  # scaled units: a standard deviation of 1 % of the feature's range


def gaussian_terms(f, mean, var, floor=VARIANCE_FLOOR) -> np.ndarray:
    """Per feature (broadcast over categories): (f - mu)^2 / s + log s, s = max(var, floor)."""
    s = np.maximum(np.asarray(var, dtype=float), floor)
    return (np.asarray(f, dtype=float) - mean) ** 2 / s + np.log(s)


def background(means: np.ndarray, variances: np.ndarray, counts=None):
    """Mean and variance of the categories' members pooled (a mixture's moments), each
    category weighted by its member count (equal weights when ``counts`` is None)."""
    w = np.ones(len(means)) if counts is None else np.asarray(counts, dtype=float)
    w = w / w.sum()
    mu = w @ means
    var = w @ (variances + means**2) - mu**2
    return mu, np.maximum(var, 0.0)


def distances(
    f: np.ndarray,
    kind: str,
    means: np.ndarray,
    variances: np.ndarray,
    consistent: np.ndarray | None = None,
    members: list[np.ndarray] | None = None,
    floor=VARIANCE_FLOOR,
) -> np.ndarray:
    """Distance of ``f`` to every category (rows of ``means``) under ``kind``.

    consistent: C x F mask of the features not marked '*' (d_mm); members: per category,
    the M_j x F matrix of its instances (d_e; for d_mm their counts weight the
    background, equal weights without them)."""
    if kind == "d_pm":
        return gaussian_terms(f, means, variances, floor).sum(axis=1)
    if kind == "d_mm":
        if consistent is None:
            raise ValueError("d_mm needs the prototypes' consistent-feature masks")
        counts = None if members is None else [len(m) for m in members]
        bg = gaussian_terms(f, *background(means, variances, counts), floor)
        own = gaussian_terms(f, means, variances, floor)
        return np.where(consistent, own, bg[None, :]).sum(axis=1)
    if kind == "d_e":
        if members is None:
            raise ValueError("d_e needs the members of every category")
        return np.array([float(np.min(np.linalg.norm(m - f, axis=1))) for m in members])
    raise ValueError(f"distance must be one of {DISTANCES}, got {kind!r}")


def nearest(f, kind, means, variances, consistent=None, members=None) -> tuple[int, np.ndarray]:
    """(index of the nearest category, all distances)."""
    d = distances(f, kind, means, variances, consistent, members)
    return int(np.argmin(d)), d
