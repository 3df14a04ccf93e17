"""Distances between an effect instance and the effect categories (thesis 3.5, 4.6).

- d_mm, modified Mahalanobis: (f - mu_j)^T S_j^-1 (f - mu_j) over the features NOT marked
  '*' in category j's prototype string;
- d_pm, pure Mahalanobis: the same over every feature;
- d_e, Euclidean exemplar distance: min over the members f' of category j of ||f - f'||.

S_j is the diagonal of category j's per-feature variances (the prototypes keep a mean and
a variance per feature, Algorithm 1; a full covariance of 133 features is singular with
the few members a category has), floored at ``VARIANCE_FLOOR`` so a feature that never
varied inside a category (a constant 0) still counts, heavily, when an instance differs
on it. Prototype distances cost O(N |E|) for N features and |E| categories; the exemplar
distance O(N sum_j |E_j|): it visits every stored member.
"""

from __future__ import annotations

import numpy as np

DISTANCES = ("d_mm", "d_pm", "d_e")
VARIANCE_FLOOR = 1e-4


def mahalanobis(f: np.ndarray, mean: np.ndarray, var: np.ndarray, mask=None) -> float:
    """Diagonal Mahalanobis distance (squared form, as the thesis prints it)."""
    diff2 = (np.asarray(f) - mean) ** 2 / np.maximum(var, VARIANCE_FLOOR)
    return float(diff2[mask].sum() if mask is not None else diff2.sum())


def distances(
    f: np.ndarray,
    kind: str,
    means: np.ndarray,
    variances: np.ndarray,
    consistent: np.ndarray | None = None,
    members: list[np.ndarray] | None = None,
) -> np.ndarray:
    """Distance of ``f`` to every category (rows of ``means``) under ``kind``.

    consistent: C x F mask of the features not marked '*' (d_mm); members: per category,
    the M_j x F matrix of its instances (d_e)."""
    if kind == "d_mm":
        if consistent is None:
            raise ValueError("d_mm needs the prototypes' consistent-feature masks")
        return np.array(
            [mahalanobis(f, m, v, c) for m, v, c in zip(means, variances, consistent, strict=True)]
        )
    if kind == "d_pm":
        return np.array([mahalanobis(f, m, v) for m, v in zip(means, variances, strict=True)])
    if kind == "d_e":
        if members is None:
            raise ValueError("d_e needs the members of every category")
        return np.array([float(np.min(np.linalg.norm(m - f, axis=1))) for m in members])
    raise ValueError(f"distance must be one of {DISTANCES}, got {kind!r}")


def nearest(f, kind, means, variances, consistent=None, members=None) -> tuple[int, np.ndarray]:
    """(index of the nearest category, all distances)."""
    d = distances(f, kind, means, variances, consistent, members)
    return int(np.argmin(d)), d
