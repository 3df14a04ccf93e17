"""Prototype strings (thesis 3.4.4, Algorithm 1): one symbol per feature per category.

For each category (an effect, an adjective or a noun) the mean and variance of every
feature over its members are computed; the (mean, variance) points of all features of all
categories are clustered with RGNG (into as many clusters as Algorithm 1 names,
``CLUSTERS``; the best of several seeded trials by MDL); each cluster is named from its
centre by a fixed rule, and every feature of every category takes its cluster's symbol.

The thesis named the clusters by hand. Our rule, on a cluster centre (mean, s: standard
deviation) measured in units of each feature's noise (see ``build``), ``small`` = 2 units:

- effects ('0', '+', '-', '*'): '*' (inconsistent change) if s > ``small`` and s > |mean|;
  else '0' (unchanged) if |mean| <= ``small``; else a consistent change, '+' or '-' by the
  sign of each feature's own mean (effects are clustered on |mean|, see ``build``).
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
    "curvature_hist": "curv_max_hist_",  # the thesis prints one curvature: we show the maximum
    "shape_index_hist": "shape_index_hist_",
    "position_xyz": ("pos_x", "pos_y", "pos_z"),
    "orientation": ("theta",),
    "size_xyz": ("dim_x", "dim_y", "dim_z"),
    "presence": ("presence",),
}


#: RGNG nodes per kind, as Algorithm 1 names them: four clusters for effects ('0', '+', '-',
#: '*'; here on the size of the change, so '+' and '-' share one and the fourth is free),
#: three for adjectives and nouns. The thesis found these counts "naturally"; on our data
#: RGNG's MDL prefers two for effects (unchanged vs the rest), and that lumped consistent
#: moves with inconsistent ones: moved-left's y was '*' and d_mm could not tell it from
#: moved-right. With four, Table 4.2's physics signs hold (y '-' for moved-left, '+' for
#: moved-right, x '-' for moved-forward, '+' for pulled).
CLUSTERS = {"effect": 4, "adjective": 3, "noun": 3}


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


def _compress(v: np.ndarray) -> np.ndarray:
    return np.sign(v) * np.log1p(np.abs(v))


def _expand(v: np.ndarray) -> np.ndarray:
    return np.sign(v) * np.expm1(np.abs(v))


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
    noise: np.ndarray | None = None,
    small: float = 2.0,
    trials: int = 3,
    seed: int = 0,
    max_nodes: int = 6,
    clusters: int | None = None,
) -> Prototypes:
    """Prototypes of every category present in ``labels`` (kind: effect, adjective, noun).

    Each feature's (mean, standard deviation) point (Algorithm 1's mu x sigma space) is
    expressed in units of that feature's ``noise`` before clustering and naming, so that
    "unchanged" means "within the noise" whatever the feature's scale (a histogram bin
    jitters by a few per cent frame to frame, a position by millimetres). ``noise``
    defaults, for effects, to the spread of each feature over the no-change category (what
    perception alone does to a still object), and otherwise to the median spread of all
    points. ``small`` is the threshold of the naming rule in those units. ``clusters``: how
    many RGNG nodes (default ``CLUSTERS[kind]``; 0: MDL chooses up to ``max_nodes``)."""
    if kind not in ("effect", "adjective", "noun"):
        raise ValueError(f"kind must be effect, adjective or noun, got {kind!r}")
    categories = sorted({str(v) for v in labels})
    labels = np.asarray(labels).astype(str)
    means, variances = category_stats(vectors, labels, categories)
    spread = np.sqrt(variances)
    if noise is None:
        if kind == "effect" and "no-change" in categories:
            noise = spread[categories.index("no-change")].copy()
        else:
            noise = np.full(means.shape[1], np.median(spread))
    floor = np.maximum(0.05 * vectors.std(axis=0), 1e-9)  # a feature that never jitters
    noise = np.maximum(np.asarray(noise, dtype=float), floor)
    # sign(v) log(1 + |v|): keeps the order (and so the rule's decisions) while taming the
    # few points hundreds of noise units out, which would squash the rest together
    # Effects are clustered on the size of the change (|mean|): an increase and a decrease
    # are the same kind of consistent change mirrored, and each feature of such a cluster
    # then takes '+' or '-' by its own sign. (Clustered signed, the few increases of a data
    # set won no cluster of their own under MDL and were swallowed by '*'.)
    signed = means / noise
    magnitude = np.abs(signed) if kind == "effect" else signed
    points = _compress(np.column_stack([magnitude.ravel(), (spread / noise).ravel()]))
    k = CLUSTERS[kind] if clusters is None else clusters
    results = [
        rgng(points, min_nodes=min(k, max_nodes), max_nodes=max_nodes if k == 0 else k,
             seed=seed * 100 + t)
        for t in range(trials)
    ]  # fmt: skip
    best = min(results, key=lambda r: r.mdl[r.k])
    centres = _expand(best.centres)
    names_of = [symbol(c[0], c[1] ** 2, kind, small) for c in centres]
    symbols = np.array(names_of)[best.labels].reshape(means.shape)
    if kind == "effect":
        consistent = np.isin(symbols, ["+", "-"])
        symbols = np.where(consistent, np.where(signed >= 0, "+", "-"), symbols)
    return Prototypes(
        names=list(names),
        categories=categories,
        means=means,
        variances=variances,
        symbols=symbols,
        clusters=best,
        cluster_symbols=names_of,
    )
