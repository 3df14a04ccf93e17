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
- adjectives and nouns ('-' or '0', '+', '*'): their features share one scale already (an
  affordance probability in [0, 1]; an appearance feature scaled to [0, 1] over the run),
  so the points are clustered in those units, and the three clusters Algorithm 1 finds
  (3.4.4.2: "naturally clustered into three categories, namely, Consistently Small,
  Consistently Large and Highly Variant") take the three names by their centres, as the
  thesis named them by looking: the centre of the smallest mean is the low symbol ('-' for
  adjectives as in Tables 4.5/4.6, '0' for nouns as in Table 4.8), of the others the one
  whose spread is the larger share of its mean is '*', the rest '+' (``rank_symbols``).
  Measured in noise units (as effects are) the many features that are 0 for every object
  made the unit a floor a thousand times smaller than a probability's spread, and a
  feature 93 % of a category's objects have was called highly variant like one half have.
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


def symbol(mean: float, var: float, small: float) -> str:
    """The name of an effect cluster's centre (see the module docstring)."""
    s = float(np.sqrt(max(var, 0.0)))
    if s > small and s > abs(mean):
        return "*"
    if abs(mean) <= small:
        return "0"
    return "+" if mean > 0 else "-"


def rank_symbols(centres: np.ndarray, kind: str) -> list[str]:
    """Adjective and noun cluster names from the centres (mean, s) by their order: the
    smallest mean the low symbol, the largest s / mean of the rest '*', the others '+'."""
    low = "-" if kind == "adjective" else "0"
    names = ["+"] * len(centres)
    order = np.argsort(centres[:, 0])
    names[order[0]] = low
    rest = order[1:]
    if len(rest) > 1:
        ratio = centres[rest, 1] / np.maximum(centres[rest, 0], 1e-12)
        names[rest[int(np.argmax(ratio))]] = "*"
    return names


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


def _noise(vectors, categories: list[str], spread: np.ndarray, kind: str, noise):
    """Each feature's noise unit (``build``'s docstring), floored where a feature never
    jitters."""
    if noise is None and kind != "effect":
        noise = np.ones(spread.shape[1])  # one shared scale (see the module docstring)
    if noise is None:
        if "no-change" in categories:  # effects
            noise = spread[categories.index("no-change")].copy()
        else:
            noise = np.full(spread.shape[1], np.median(spread))
    floor = np.maximum(0.05 * vectors.std(axis=0), 1e-9)  # a feature that never jitters
    return np.maximum(np.asarray(noise, dtype=float), floor)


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
    expressed in units of that feature's ``noise`` before clustering and naming. For
    effects ``noise`` defaults to the spread of each feature over the no-change category
    (what perception alone does to a still object; else the median spread of all points),
    so that "unchanged" means "within the noise" whatever the feature's scale (a histogram
    bin jitters by a few per cent frame to frame, a position by millimetres); ``small`` is
    the effect rule's threshold in those units. Adjectives and nouns default to 1 (their
    features share one scale; their clusters are named by ``rank_symbols``). ``clusters``: how
    many RGNG nodes (default ``CLUSTERS[kind]``; 0: MDL chooses up to ``max_nodes``)."""
    if kind not in ("effect", "adjective", "noun"):
        raise ValueError(f"kind must be effect, adjective or noun, got {kind!r}")
    categories = sorted({str(v) for v in labels})
    labels = np.asarray(labels).astype(str)
    means, variances = category_stats(vectors, labels, categories)
    spread = np.sqrt(variances)
    noise = _noise(vectors, categories, spread, kind, noise)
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
    # Adjectives and nouns are clustered on their distinct points: most affordance
    # probabilities are 0 for every object of every category (no behavior makes most
    # effects), and hundreds of copies of (0, 0) drew the nodes to the low corner, where
    # two of the three split hairs between 0 and 0.02 while the consistently large and
    # the highly variant shared the third. Each feature then takes its nearest centre.
    fit = points if kind == "effect" else np.unique(np.round(points, 3), axis=0)
    results = [
        rgng(fit, min_nodes=min(k, max_nodes), max_nodes=max_nodes if k == 0 else k,
             seed=seed * 100 + t)
        for t in range(trials)
    ]  # fmt: skip
    best = min(results, key=lambda r: r.mdl[r.k])
    if kind != "effect":
        nearest = ((points[:, None, :] - best.centres[None, :, :]) ** 2).sum(axis=2)
        best = dataclasses.replace(best, labels=np.argmin(nearest, axis=1))
    centres = _expand(best.centres)
    if kind == "effect":
        names_of = [symbol(c[0], c[1] ** 2, small) for c in centres]
    else:
        names_of = rank_symbols(centres, kind)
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
