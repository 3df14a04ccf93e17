"""Affordance learning (thesis 3.3): per behavior, ReliefF -> the features of positive
weight -> an SVM with probability estimates predicting the effect label.

ReliefF (``core.relief``: skrebate's weights, vectorised) ranks the features of the training
data; the SVM is scikit-learn's SVC (LibSVM, as in the thesis) in a pipeline with standardisation.
How many of the ReliefF-ranked features of positive weight to keep (the thesis keeps all of
them; most of ours are noisy histogram bins), C and gamma are chosen together by an inner
stratified cross-validation on the training data alone (``KEEP``, ``GRID``); the ranking is
computed once on the training data and reused by the inner folds. A prediction is the SVM's
own decision; its probability estimates (Platt scaling) give the affordance vectors
(thesis 3.4.2): A48 = for each behavior the 8 effect probabilities of its SVM; A8 = for
each effect the maximum over behaviors.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
from sklearn.model_selection import StratifiedGroupKFold, StratifiedKFold

from bus_schema.affordance import SELECTIONS
from bus_schema.sim import EFFECTS
from core import parallel, relief, svm, tool_relations
from core.features import LAYOUT

GRID = {"svc__C": [1.0, 10.0, 100.0, 1000.0], "svc__gamma": ["scale", 0.01, 0.1, 1.0]}
KEEP = (8, 16, 32, None)  # the top-k ReliefF features tried (None: every positive weight)


@dataclasses.dataclass
class BehaviorModel:
    """One behavior's predictor: the selected feature indices, the fitted pipeline (None
    when the behavior only ever produced one effect), and that effect."""

    selected: np.ndarray
    pipeline: object | None
    constant: str | None = None
    params: dict = dataclasses.field(default_factory=dict)

    def predict(self, features: np.ndarray) -> np.ndarray:
        """The SVM's decision for each row: N effect labels."""
        features = np.atleast_2d(features)
        if self.pipeline is None:
            return np.array([self.constant] * len(features))
        return self.pipeline.predict(features[:, self.selected])

    def probabilities(self, features: np.ndarray) -> np.ndarray:
        """N x 8 effect probabilities in EFFECTS order."""
        features = np.atleast_2d(features)
        out = np.zeros((len(features), len(EFFECTS)))
        if self.pipeline is None:
            out[:, EFFECTS.index(self.constant)] = 1.0
            return out
        proba = self.pipeline.predict_proba(features[:, self.selected])
        for k, label in enumerate(self.pipeline.classes_):
            out[:, EFFECTS.index(label)] = proba[:, k]
        return out


#: The ablation's features: the box pose and dimensions only (what the object's place and
#: size alone predict). The selections themselves are the contract's (bus_schema.affordance).
GEOMETRY = ("pos_x", "pos_y", "pos_z", "theta", "dim_x", "dim_y", "dim_z")


def geometry_of(n_features: int) -> np.ndarray | None:
    """The indices of the geometry a row of ``n_features`` values holds: the box's pose and
    size (``GEOMETRY``) in perception's layout; the object's box and every relation in a
    tool push's row (``core.tool_relations``); None for any other width."""
    if n_features == len(LAYOUT):
        return np.array([LAYOUT.index(n) for n in GEOMETRY])
    if n_features == tool_relations.WIDTH:
        return tool_relations.geometry()
    return None


def select_features(x: np.ndarray, y: np.ndarray, selection: str) -> np.ndarray:
    """The candidate features, in the order the keep counts take them from."""
    if selection == "relief":
        return relief.ranking(x, y)
    if selection == "all":
        return np.arange(x.shape[1])
    if selection == "geometry":
        geometry = geometry_of(x.shape[1])
        if geometry is None:
            raise ValueError(f"rows of {x.shape[1]} values have no known geometry")
        return geometry
    raise ValueError(f"selection must be one of {SELECTIONS}, got {selection!r}")


def candidates(
    ranked: np.ndarray, selection: str, n_features: int = len(LAYOUT)
) -> list[tuple[str, np.ndarray]]:
    """The feature sets the inner cross-validation chooses from, each named.

    ReliefF: its top-k for each k in ``KEEP``, and the same top-k with the box's pose and
    size (``GEOMETRY``) put in whatever their rank. ReliefF weighs one feature at a time
    against neighbours found over all 133, most of them surface histograms, so a
    feature that matters only jointly with another (reach is a function of x and y
    together) can rank low; whether the box belongs in is then the inner folds' choice.
    A tool push's row puts in the object's box and the relations (``geometry_of``); data of
    another width (``n_features``) has no box to put in. The other selections are one set
    each."""
    if selection != "relief":
        return [(selection, ranked)]
    geometry = geometry_of(n_features)
    with_box = geometry is not None
    out = []
    for keep in KEEP:
        if keep is not None and keep >= len(ranked):
            continue
        top = ranked[:keep]
        out.append((f"top{len(top)}", top))
        if keep is not None and with_box:
            extra = top[~np.isin(top, geometry)]
            out.append((f"pose+size+top{len(top)}", np.concatenate([geometry, extra])))
    return out


def fit_behavior(
    x: np.ndarray,
    y: np.ndarray,
    seed: int = 0,
    selection: str = "relief",
    probability: bool = True,
) -> BehaviorModel:
    """The candidate features (ReliefF's ranking by default), then which feature set to
    keep (``candidates``), C and gamma by inner cross-validation on this data, then the SVM
    refitted on all of it, with probability estimates unless ``probability`` is off (a
    prediction is the SVM's decision either way; Platt scaling costs five more fits)."""
    labels = np.unique(y)
    if len(labels) == 1:
        return BehaviorModel(selected=np.arange(x.shape[1]), pipeline=None, constant=str(labels[0]))
    ranked = select_features(x, y, selection)
    sets = candidates(ranked, selection, x.shape[1])
    best, best_score, params = (sets[-1], {}), -1.0, {}
    splits = svm.inner_splits(x, y, seed)
    if splits:
        found = svm.search(x, y, GRID, splits, seed, [columns for _, columns in sets])
        for candidate, (chosen, score) in zip(sets, found, strict=True):
            if score > best_score + 1e-12:
                best, best_score = (candidate, chosen), score
        params = {**best[1], "features": best[0][0], "keep": len(best[0][1])}
    selected = np.sort(best[0][1])
    final = svm.fit(x[:, selected], y, best[1] or svm.DEFAULT, seed, probability)
    return BehaviorModel(selected=selected, pipeline=final, params=params)


def outer_folds(
    x: np.ndarray,
    y: np.ndarray,
    folds: int = 5,
    seed: int = 0,
    selection: str = "relief",
    groups: np.ndarray | None = None,
) -> tuple[list[tuple[np.ndarray, np.ndarray]], list]:
    """The outer folds of ``cross_validate`` (train, test index pairs) and a ``delayed``
    job for each (its test fold's predictions), for a caller that runs the jobs of many
    behaviors in one pool; ``fold_scores`` turns their results into the figures."""
    _, counts = np.unique(y, return_counts=True)
    n = int(min(folds, counts.max()))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        if groups is None:
            splits = list(StratifiedKFold(n, shuffle=True, random_state=seed).split(x, y))
        else:
            kinds = len(np.unique(groups))  # two hooks: each held out in turn
            splitter = StratifiedGroupKFold(min(folds, kinds), shuffle=True, random_state=seed)
            splits = list(splitter.split(x, y, groups))
    jobs = [parallel.delayed(_fold)(x, y, train, test, seed, selection) for train, test in splits]
    return splits, jobs


def fold_scores(y: np.ndarray, splits: list, results: list) -> tuple[list[float], list[str]]:
    """(accuracy of each outer fold, every sample's out-of-fold prediction in order) from
    the results of ``outer_folds``'s jobs."""
    scores = []
    out = np.empty(len(y), dtype=object)
    for (_, test), predicted in zip(splits, results, strict=True):
        out[test] = predicted
        scores.append(float(np.mean(predicted == y[test])))
    return scores, [str(p) for p in out]


def cross_validate(
    x: np.ndarray,
    y: np.ndarray,
    folds: int = 5,
    seed: int = 0,
    predictions: list | None = None,
    selection: str = "relief",
    groups: np.ndarray | None = None,
) -> list[float]:
    """Accuracy of each outer fold (stratified); ReliefF, the keep count, C and gamma and
    the SVM chosen and refitted on each fold's training data alone.

    Thesis Table 4.1 uses 5 folds; with fewer examples of the largest class than folds,
    as many folds as it has (a rarer class then misses some folds, as scikit-learn warns).
    ``groups`` (one name per sample, the object's): folds grouped by it, so that no object
    of a test fold was seen in training. ``predictions``, when given, receives each
    sample's out-of-fold prediction (in order)."""
    splits, jobs = outer_folds(x, y, folds, seed, selection, groups)
    scores, predicted = fold_scores(y, splits, parallel.run(jobs))
    if predictions is not None:
        predictions.extend(predicted)
    return scores


def _fold(x, y, train, test, seed: int, selection: str) -> np.ndarray:
    """One outer fold: fit on ``train`` alone, predict ``test``."""
    model = fit_behavior(x[train], y[train], seed, selection, probability=False)
    return model.predict(x[test])


def affordance_vectors(models: dict[str, BehaviorModel], features: np.ndarray):
    """(A48, A8) of one object: behaviors (``models`` order) x 8 effects; max per effect.
    ``features`` N x F: (N x 48, N x 8), a row per object."""
    x = np.asarray(features, dtype=float)
    per = np.stack([m.probabilities(np.atleast_2d(x)) for m in models.values()], axis=1)
    a48, a8 = per.reshape(len(per), -1), per.max(axis=1)  # N x behaviors x 8
    return (a48, a8) if x.ndim == 2 else (a48[0], a8[0])
