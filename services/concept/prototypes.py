"""Prototype strings (thesis 3.4.4, Algorithm 1): one symbol per feature per category.

For each category (an effect, an adjective or a noun) the mean and variance of every
feature over its members are computed; the (mean, variance) points of all features of all
categories are clustered with RGNG (MDL picks the count; the best of several seeded trials
by MDL); each cluster is named from its centre by a fixed rule, and every feature of every
category takes its cluster's symbol.

The thesis named the clusters by hand. Our rule, with s = sqrt(variance) of the centre and
the features scaled to [0, 1] (effects: differences in [-1, 1]):

- effects ('0', '+', '-', '*'): '*' (inconsistent change) if s > ``small`` and s > |mean|;
  else '0' (unchanged) if |mean| <= ``small``; else '+' or '-' by the sign of the mean.
- adjectives and nouns ('-' or '0', '+', '*'): '*' (highly variant) if s > ``small`` and
  s > mean / 2; else '+' (consistently large) if mean > ``small``; else the low symbol
  ('-' for adjectives as in Tables 4.5/4.6, '0' for nouns as in Table 4.8).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from services.concept.rgng import RGNGResult, rgng

#: The thesis's table columns (Tables 4.2 and 4.8) as slices of the perception layout.
TABLE_COLUMNS = {
    "azimuth_hist": "azimuth_hist_",
    "zenith_hist": "zenith_hist_",
    "curvature_hist": "k_max_hist_",  # the thesis prints one curvature: we show the maximum
    "shape_index_hist": "shape_index_hist_",
    "position_xyz": ("pos_x", "pos_y", "pos_z"),
    "orientation": ("theta",),
    "size_xyz": ("dim_x", "dim_y", "dim_z"),
    "presence": ("presence",),
}


def symbol(mean: float, var: float, kind: str, small: float) -> str:
    """The name of a cluster centre (see the module docstring)."""
    s = float(np.sqrt(max(var, 0.0)))
    if kind == "effect":
        if s > small and s > abs(mean):
            return "*"
        if abs(mean) <= small:
            return "0"
        return "+" if mean > 0 else "-"
    if s > small and s > mean / 2:
        return "*"
    if mean > small:
        return "+"
    return "-" if kind == "adjective" else "0"


@dataclasses.dataclass
class Prototypes:
    """Per category: the mean, the variance and the symbol of every feature."""

    names: list[str]  # feature names
    categories: list[str]
    means: np.ndarray  # C x F
    variances: np.ndarray  # C x F
    symbols: np.ndarray  # C x F, one character each
    clusters: RGNGResult
    cluster_symbols: list[str]

    def string(self, category: str, columns: dict | None = None) -> dict[str, str]:
        """The category's prototype string, whole (key ``all``) or by table column."""
        row = self.symbols[self.categories.index(category)]
        if columns is None:
            return {"all": "".join(row)}
        out = {}
        for column, spec in columns.items():
            if isinstance(spec, str):
                idx = [i for i, n in enumerate(self.names) if n.startswith(spec)]
            else:
                idx = [self.names.index(n) for n in spec if n in self.names]
            out[column] = "".join(row[idx])
        return out

    def consistent(self, category: str) -> np.ndarray:
        """Mask of the features not marked '*' (what d_mm compares)."""
        return self.symbols[self.categories.index(category)] != "*"


def category_stats(vectors: np.ndarray, labels: np.ndarray, categories: list[str]):
    """Means and variances (population, Eq. 3.9-3.10) of the vectors of each category."""
    means = np.array([vectors[labels == c].mean(axis=0) for c in categories])
    variances = np.array([vectors[labels == c].var(axis=0) for c in categories])
    return means, variances


def build(
    vectors: np.ndarray,
    labels: np.ndarray,
    names: list[str],
    kind: str,
    *,
    small: float = 0.05,
    trials: int = 3,
    seed: int = 0,
    max_nodes: int = 6,
) -> Prototypes:
    """Prototypes of every category present in ``labels`` (kind: effect, adjective, noun)."""
    if kind not in ("effect", "adjective", "noun"):
        raise ValueError(f"kind must be effect, adjective or noun, got {kind!r}")
    categories = sorted({str(v) for v in labels})
    labels = np.asarray(labels).astype(str)
    means, variances = category_stats(vectors, labels, categories)
    points = np.column_stack([means.ravel(), variances.ravel()])
    results = [rgng(points, max_nodes=max_nodes, seed=seed * 100 + t) for t in range(trials)]
    best = min(results, key=lambda r: r.mdl[r.k])
    names_of = [symbol(c[0], c[1], kind, small) for c in best.centres]
    symbols = np.array(names_of)[best.labels].reshape(means.shape)
    return Prototypes(
        names=list(names),
        categories=categories,
        means=means,
        variances=variances,
        symbols=symbols,
        clusters=best,
        cluster_symbols=names_of,
    )
