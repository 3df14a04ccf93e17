"""Affordance learning (thesis 3.3): per behavior, ReliefF -> the features of positive
weight -> an SVM with probability estimates predicting the effect label.

ReliefF from skrebate (Urbanowicz et al. 2018); the SVM is scikit-learn's SVC (LibSVM, as
in the thesis) in a pipeline with standardisation, its C and gamma chosen by an inner
stratified cross-validation. Affordance vectors (thesis 3.4.2): A48 = for each behavior the
8 effect probabilities of its SVM; A8 = for each effect the maximum over behaviors.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
from sklearn.model_selection import GridSearchCV, StratifiedKFold
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from skrebate import ReliefF

# LibSVM's probabilities (Platt scaling) are the thesis's; scikit-learn 1.9 deprecates the
# flag in favour of CalibratedClassifierCV (pinned < 1.11 until that is weighed): say it
# once in the README, not on every fit in the services' logs.
warnings.filterwarnings(
    "ignore", message="The `probability` parameter was deprecated", category=FutureWarning
)

EFFECTS = ("moved-left", "moved-right", "moved-forward", "pulled", "grasped", "knocked",
           "disappeared", "no-change")  # fmt: skip
GRID = {"svc__C": [1.0, 10.0, 100.0], "svc__gamma": ["scale", 0.01, 0.1]}


@dataclasses.dataclass
class BehaviorModel:
    """One behavior's predictor: the selected feature indices, the fitted pipeline (None
    when the behavior only ever produced one effect), and that effect."""

    selected: np.ndarray
    pipeline: object | None
    constant: str | None = None
    params: dict = dataclasses.field(default_factory=dict)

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


def relief_selection(x: np.ndarray, y: np.ndarray, neighbours: int = 10) -> np.ndarray:
    """Indices of the features whose ReliefF weight is > 0 (all of them if none is)."""
    varying = np.flatnonzero(x.std(axis=0) > 0)
    relief = ReliefF(n_neighbors=min(neighbours, len(x) - 1), n_jobs=1)
    relief.fit(x[:, varying], y)
    chosen = varying[relief.feature_importances_ > 0]
    return chosen if chosen.size else varying


#: Feature selections: the thesis's ReliefF (weight > 0); every feature; the box pose and
#: dimensions only (an ablation: what the object's place and size alone predict).
SELECTIONS = ("relief", "all", "geometry")
GEOMETRY = ("pos_x", "pos_y", "pos_z", "theta", "dim_x", "dim_y", "dim_z")


def select_features(x: np.ndarray, y: np.ndarray, selection: str) -> np.ndarray:
    if selection == "relief":
        return relief_selection(x, y)
    if selection == "all":
        return np.arange(x.shape[1])
    if selection == "geometry":
        from services.perception.features import LAYOUT

        return np.array([LAYOUT.index(n) for n in GEOMETRY])
    raise ValueError(f"selection must be one of {SELECTIONS}, got {selection!r}")


def fit_behavior(
    x: np.ndarray, y: np.ndarray, seed: int = 0, selection: str = "relief"
) -> BehaviorModel:
    """The selected features (ReliefF by default), then the SVM with C and gamma chosen by
    inner cross-validation."""
    labels, counts = np.unique(y, return_counts=True)
    if len(labels) == 1:
        return BehaviorModel(selected=np.arange(x.shape[1]), pipeline=None, constant=str(labels[0]))
    selected = select_features(x, y, selection)
    pipeline = make_pipeline(StandardScaler(), SVC(probability=True, random_state=seed))
    folds = int(min(3, counts.min()))
    if folds >= 2:
        search = GridSearchCV(
            pipeline, GRID, cv=StratifiedKFold(folds, shuffle=True, random_state=seed)
        )
        search.fit(x[:, selected], y)
        pipeline, params = search.best_estimator_, search.best_params_
    else:  # a class with one example: no inner folds, default parameters
        pipeline.fit(x[:, selected], y)
        params = {}
    return BehaviorModel(selected=selected, pipeline=pipeline, params=params)


def cross_validate(
    x: np.ndarray,
    y: np.ndarray,
    folds: int = 5,
    seed: int = 0,
    predictions: list | None = None,
    selection: str = "relief",
) -> list[float]:
    """Accuracy of each outer fold (stratified); ReliefF and the SVM refitted in every fold.

    Thesis Table 4.1 uses 5 folds; with fewer examples of the largest class than folds,
    as many folds as it has (a rarer class then misses some folds, as scikit-learn warns).
    ``predictions``, when given, receives each sample's out-of-fold prediction (in order)."""
    _, counts = np.unique(y, return_counts=True)
    splitter = StratifiedKFold(int(min(folds, counts.max())), shuffle=True, random_state=seed)
    scores = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        splits = list(splitter.split(x, y))
    out = np.empty(len(y), dtype=object)
    for train, test in splits:
        model = fit_behavior(x[train], y[train], seed, selection)
        predicted = np.array(EFFECTS)[model.probabilities(x[test]).argmax(axis=1)]
        out[test] = predicted
        scores.append(float(np.mean(predicted == y[test])))
    if predictions is not None:
        predictions.extend(str(p) for p in out)
    return scores


def affordance_vectors(models: dict[str, BehaviorModel], features: np.ndarray):
    """(A48, A8) of one object: behaviors (``models`` order) x 8 effects; max per effect."""
    a48 = np.stack([m.probabilities(features)[0] for m in models.values()])
    return a48.reshape(-1), a48.max(axis=0)
