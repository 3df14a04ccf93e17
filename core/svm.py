"""The learners' SVM: standardisation and scikit-learn's SVC (LibSVM), C and gamma chosen by
an inner cross-validation, as ``GridSearchCV(make_pipeline(StandardScaler(), SVC()), ...)``
chooses them, without its overhead.

Each inner split is standardised once and every candidate (feature set, C, gamma) is fitted
on it: a scaler's statistics are column by column, so the columns of a candidate feature set
scaled with the others are the same numbers as scaled alone. The choice is GridSearchCV's:
the candidate of the highest mean accuracy over the splits, the first of equals in the
grid's order (C, then gamma): the same choice and the same predictions as GridSearchCV
(tests/unit/test_svm.py keeps it so on real data), in a fraction of its time (most of
GridSearchCV's went to cloning pipelines and re-validating arrays, not to LibSVM; the
figures: docs/results.md, "Measurements behind the code").
"""

from __future__ import annotations

import contextlib
import itertools
import threading
import warnings
from collections.abc import Iterator

import numpy as np
import sklearn
from sklearn.model_selection import StratifiedKFold
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC, _libsvm
from sklearn.utils import check_random_state

#: LibSVM's probabilities (Platt scaling) are the thesis's; scikit-learn 1.9 deprecates the
#: flag in favour of CalibratedClassifierCV (pinned < 1.11 until that is weighed).
warnings.filterwarnings(
    "ignore", message="The `probability` parameter was deprecated", category=FutureWarning
)


_NO_WEIGHTS = np.empty(0, dtype=np.float64)


class _Stream:
    """LibSVM's one random stream (a process-wide generator that every fit reseeds, and a
    fit with probabilities draws from for Platt scaling's folds): fits without
    probabilities share it, a fit with them has it alone, so that jobs on threads
    (``core.parallel``) get the numbers they get one after another."""

    def __init__(self) -> None:
        self._lock = threading.Condition()
        self._sharing = 0
        self._alone = False

    @contextlib.contextmanager
    def shared(self) -> Iterator[None]:
        with self._lock:
            self._lock.wait_for(lambda: not self._alone)
            self._sharing += 1
        try:
            yield
        finally:
            with self._lock:
                self._sharing -= 1
                self._lock.notify_all()

    @contextlib.contextmanager
    def alone(self) -> Iterator[None]:
        with self._lock:
            self._lock.wait_for(lambda: not self._alone and self._sharing == 0)
            self._alone = True
        try:
            yield
        finally:
            with self._lock:
                self._alone = False
                self._lock.notify_all()


STREAM = _Stream()


DEFAULT = {"svc__C": 1.0, "svc__gamma": "scale"}  # SVC's own, where no inner search can run


def inner_splits(x: np.ndarray, y: np.ndarray, seed: int, most: int = 3) -> list:
    """The inner search's stratified, shuffled folds (train, test index pairs): ``most``, or
    as many as the rarest class of two or more rows has; none when no class has two. A
    class of one row (one odd label among hundreds: an object that rolled off under a top
    grasp) lands in one fold and does not count: letting it count took the search away,
    the SVM falling back to its defaults for the whole behavior (MuJoCo's top-grasp, one
    moved-left among 413: Table 4.1 5 points down, docs/engines.md)."""
    _, counts = np.unique(y, return_counts=True)
    counted = counts[counts >= 2]
    if len(counted) < 2:
        return []
    folds = int(min(most, counted.min()))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return list(StratifiedKFold(folds, shuffle=True, random_state=seed).split(x, y))


def candidates(grid: dict[str, list]) -> list[dict]:
    """The grid's parameter sets in GridSearchCV's order (keys sorted, the last fastest)."""
    keys = sorted(grid)
    product = itertools.product(*(grid[k] for k in keys))
    return [dict(zip(keys, values, strict=True)) for values in product]


def _svc(params: dict, seed: int, probability: bool = False) -> SVC:
    return SVC(C=params["svc__C"], gamma=params["svc__gamma"], random_state=seed,
               probability=probability)  # fmt: skip


def search(
    x: np.ndarray,
    y: np.ndarray,
    grid: dict[str, list],
    splits: list[tuple[np.ndarray, np.ndarray]],
    seed: int,
    column_sets: list[np.ndarray] | None = None,
) -> list[tuple[dict, float]]:
    """For each column set (default: all columns), the best (parameters, mean accuracy) of
    the grid over the inner ``splits`` (train, test index pairs)."""
    sets = column_sets if column_sets is not None else [np.arange(x.shape[1])]
    params = candidates(grid)
    scores = np.zeros((len(sets), len(params), len(splits)))
    # the arrays are checked once here, not again by each of the hundreds of fits
    x = np.ascontiguousarray(x, dtype=np.float64)
    if not np.isfinite(x).all():
        raise ValueError("the features hold NaN or infinite values")
    with sklearn.config_context(assume_finite=True, skip_parameter_validation=True):
        _fill(scores, x, y, sets, params, splits, seed)
    out = []
    for s in range(len(sets)):
        means = np.average(scores[s], axis=1)
        best = int(np.argmax(means))  # the first of the highest (GridSearchCV's rank "min")
        out.append((params[best], float(means[best])))
    return out


def _fill(scores, x, y, sets, params, splits, seed: int) -> None:
    """scores[set, params, split]: the accuracy of each candidate on each inner split."""
    random_seed = check_random_state(seed).randint(np.iinfo("i").max)  # each fit's, as SVC's
    for k, (train, test) in enumerate(splits):
        scaler = StandardScaler().fit(x[train])
        x_train, x_test = scaler.transform(x[train]), scaler.transform(x[test])
        classes, labels = np.unique(y[train], return_inverse=True)
        labels = np.asarray(labels, dtype=np.float64)
        for s, columns in enumerate(sets):
            rbf = _Rbf(x_train[:, columns], x_test[:, columns])
            for p, values in enumerate(params):
                found = rbf.fit_predict(labels, values, len(classes), random_seed)
                scores[s, p, k] = np.average(classes.take(found) == y[test])


class _Rbf:
    """Fits of an RBF SVC on standardised training rows ``a``, predicting rows ``b``, by
    LibSVM directly: the same calls with the same arguments as scikit-learn's own ``fit``
    and ``predict`` (sklearn.svm._base: c_svc, its defaults), without its per-call
    validation, which took as long as LibSVM at these sizes. The kernel matrices are
    computed once per gamma by numpy and LibSVM is given them (kernel "precomputed"):
    faster, and every prediction the RBF kernel's own (``tests/unit/test_svm.py`` checks the
    two agree; the figures: docs/results.md, "Measurements behind the code")."""

    def __init__(self, a: np.ndarray, b: np.ndarray):
        self.a, self.b = np.ascontiguousarray(a), np.ascontiguousarray(b)
        self.kernels: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        sq_a, sq_b = (self.a**2).sum(axis=1), (self.b**2).sum(axis=1)
        self.d_aa = np.maximum(sq_a[:, None] + sq_a[None, :] - 2 * self.a @ self.a.T, 0)
        self.d_ba = np.maximum(sq_b[:, None] + sq_a[None, :] - 2 * self.b @ self.a.T, 0)

    def gamma(self, value) -> float:
        if value == "scale":
            var = self.a.var()
            return 1.0 / (self.a.shape[1] * var) if var != 0 else 1.0
        return float(value)

    def fit_predict(self, labels, params: dict, n_classes: int, random_seed: int) -> np.ndarray:
        """The class index predicted for each row of ``b``."""
        gamma = self.gamma(params["svc__gamma"])
        if gamma not in self.kernels:
            self.kernels[gamma] = (np.exp(-gamma * self.d_aa), np.exp(-gamma * self.d_ba))
        kernel, (train, test) = "precomputed", self.kernels[gamma]
        _libsvm.set_verbosity_wrap(0)  # SVC(verbose=False) sets it before each fit: a global
        with STREAM.shared():
            fitted = _libsvm.fit(
                train, labels, svm_type=0, sample_weight=_NO_WEIGHTS,
                class_weight=np.ones(n_classes), kernel=kernel, C=float(params["svc__C"]),
                nu=0.5, probability=False, degree=3, shrinking=True, tol=1e-3, cache_size=200,
                coef0=0.0, gamma=gamma, epsilon=0.1, max_iter=-1, random_seed=random_seed,
            )  # fmt: skip
        support, vectors, n_support, dual, intercept, prob_a, prob_b = fitted[:7]
        predicted = _libsvm.predict(
            test, support, vectors, n_support, dual, intercept, prob_a, prob_b, svm_type=0,
            kernel=kernel, degree=3, coef0=0.0, gamma=gamma, cache_size=200,
        )  # fmt: skip
        return np.asarray(predicted, dtype=np.intp)


def fit_predict(
    x: np.ndarray, y: np.ndarray, x_test: np.ndarray, params: dict, seed: int
) -> np.ndarray:
    """The labels ``fit(x, y, params, seed, probability=False)`` predicts for ``x_test``,
    without keeping the model (a cross-validation's outer fold)."""
    with sklearn.config_context(assume_finite=True, skip_parameter_validation=True):
        scaler = StandardScaler().fit(x)
        classes, labels = np.unique(y, return_inverse=True)
        if len(classes) < 2:
            raise ValueError(f"only one class ({classes[0]!r}) to learn")
        rbf = _Rbf(scaler.transform(x), scaler.transform(x_test))
        random_seed = check_random_state(seed).randint(np.iinfo("i").max)
        found = rbf.fit_predict(np.asarray(labels, dtype=np.float64), params, len(classes),
                                random_seed)  # fmt: skip
    return classes.take(found)


def fit(x: np.ndarray, y: np.ndarray, params: dict, seed: int, probability: bool) -> Pipeline:
    """The standardised SVC with ``params`` fitted on all of ``x`` (a scikit-learn Pipeline,
    as GridSearchCV's refit gives)."""
    model = make_pipeline(StandardScaler(), _svc(params, seed, probability))
    with STREAM.alone() if probability else STREAM.shared():
        return model.fit(x, y)
