"""Adjective and noun learners (thesis 3.4.2, 3.4.3): SVMs from affordances or appearance.

Inputs per noun instance (one placement of one object): its appearance (the perception
features before acting), A48 (for each behavior the 8 effect probabilities of its
affordance SVM) and A8 (for each effect the maximum over behaviors). Models:

- A48-AL / A8-AL / SAL: per adjective pair, an SVM on A48 / A8 / appearance;
- A48-NL / A8-NL / SNL: one 4-class noun SVM on A48 / A8 / appearance;
- AS-AL / AS-NL (past the thesis): the same on A48 and the appearance side by side.

Which of these names objects by default (``CANDIDATES``, a list fixed before any figure was
looked at): per target (the noun, each adjective pair) the one whose cross-validation grouped
by object ranks first, so that the words hold for objects never seen (``choose``; ties go
to the earlier in the list). ``learn`` records the choice; the thesis's A48 stays
selectable by name.

``learn`` fits every model of a run's noun instances (a parallel job each, ``model``: the
CV scores and the fit) and the adjective prototypes over A48 and A8. Each is
scikit-learn's SVC with probability estimates (LibSVM and Platt scaling, as the thesis),
after standardisation, C and gamma chosen by an inner 3-fold search. Accuracy:
stratified 5-fold cross-validation over the instances (the thesis's protocol), and, as a
stricter figure, grouped by object so no object is in both training and test folds.
"""

from __future__ import annotations

import warnings

import numpy as np
from sklearn.model_selection import GroupKFold, StratifiedKFold

from bus_schema.concept import Skipped, WordFigure
from core import parallel, svm
from core.parallel import delayed
from core.vocabulary import PAIRS
from services.concept import prototypes

INPUTS = {"A48": "a48", "A8": "a8", "S": "appearance", "AS": "A48 and appearance"}
#: the naming models' inputs, in the order a tie is broken (fixed before any figure)
CANDIDATES = ("A48", "A8", "S", "AS")
GRID = {"svc__C": [1.0, 10.0, 100.0], "svc__gamma": ["scale", 0.1]}


def model_name(inputs: str, target: str) -> str:
    """``A48-AL``, ``A8-NL``, ``SAL``, ``SNL`` (thesis names)."""
    suffix = "NL" if target == "noun" else "AL"
    return f"{inputs}{suffix}" if inputs == "S" else f"{inputs}-{suffix}"


def best_params(x: np.ndarray, y: np.ndarray, seed: int = 0) -> dict:
    """C and gamma by an inner stratified search (``core.svm``: GridSearchCV's choice), or
    SVC's own where a class has too few rows to fold."""
    if len(np.unique(y)) < 2:
        raise ValueError(f"only one class ({y[0]!r}) to learn")
    splits = svm.inner_splits(x, y, seed)
    if not splits:
        return dict(svm.DEFAULT)
    ((params, _),) = svm.search(x, y, GRID, splits, seed)
    return params


def fit_svm(x: np.ndarray, y: np.ndarray, seed: int = 0, probability: bool = True):
    """A standardised SVC with probabilities (LibSVM's Platt scaling; off when only its
    decisions are wanted), C and gamma by ``best_params``."""
    return svm.fit(x, y, best_params(x, y, seed), seed, probability)


def predict_fold(x: np.ndarray, y: np.ndarray, x_test: np.ndarray, seed: int = 0) -> np.ndarray:
    """What ``fit_svm(x, y, seed)`` predicts for ``x_test``, the model not kept (an outer
    fold of a cross-validation)."""
    return svm.fit_predict(x, y, x_test, best_params(x, y, seed), seed)


def cross_validate(
    x: np.ndarray, y: np.ndarray, groups: np.ndarray | None = None, folds: int = 5, seed: int = 0
) -> list[float]:
    """Accuracy per fold: stratified (groups None) or grouped by object."""
    y = np.asarray(y)
    if groups is None:
        _, counts = np.unique(y, return_counts=True)
        splitter = StratifiedKFold(int(min(folds, counts.max())), shuffle=True, random_state=seed)
        splits = splitter.split(x, y)
    else:
        splits = GroupKFold(min(folds, len(set(groups)))).split(x, y, groups)
    scores = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        for train, test in splits:
            if len(set(y[train])) < 2:
                scores.append(float(np.mean(y[test] == y[train][0])))
                continue
            predicted = predict_fold(x[train], y[train], x[test], seed)
            scores.append(float(np.mean(predicted == y[test])))
    return scores


def predict(model, x: np.ndarray) -> tuple[str, float, dict[str, float]]:
    """(label, its confidence, every class's probability) for one input vector."""
    proba = model.predict_proba(np.atleast_2d(x))[0]
    classes = [str(c) for c in model.classes_]
    k = int(np.argmax(proba))
    return classes[k], float(proba[k]), dict(zip(classes, proba.tolist(), strict=True))


def model(x, y, groups, folds: int, seed: int):
    """One word model: its stratified and by-object CV scores, and the model fitted on all."""
    scores = cross_validate(x, y, folds=folds, seed=seed)
    grouped = cross_validate(x, y, groups=groups, folds=folds, seed=seed)
    return scores, grouped, fit_svm(x, y, seed)


def choose(
    accuracy: dict[str, WordFigure | Skipped], target: str
) -> tuple[str | None, float | None]:
    """The naming model of ``target`` (``CANDIDATES``' by-object ranking: the model name) and
    an honest figure for the choice: per by-object fold, the model chosen on the other folds'
    scores, scored on that fold (the choice never sees the objects it is scored on). (None,
    None) when no candidate was learned."""
    rows = [(accuracy.get(f"{model_name(c, target)}:{target}"), model_name(c, target))
            for c in CANDIDATES]  # fmt: skip
    rows = [(r, name) for r, name in rows if isinstance(r, WordFigure)]
    if not rows:
        return None, None
    best = max(rows, key=lambda rn: (rn[0].by_object, -rows.index(rn)))[1]
    folds = np.array([r.by_object_folds for r, _ in rows])  # models x folds
    held = []
    for k in range(folds.shape[1]):
        others = np.delete(folds, k, axis=1).mean(axis=1) if folds.shape[1] > 1 else folds[:, 0]
        held.append(folds[int(np.argmax(others)), k])  # argmax: ties to the earlier
    return best, float(np.mean(held))


def learn(instances: list, scale, *, folds: int, seed: int, extra: dict | None = None):
    """Fitted adjective and noun models, their CV accuracy, and their prototypes, from the
    noun ``instances`` (``learn.Instance``, their A48 and A8 set) and the run's ``scale``.
    ``extra``: more inputs (name -> one row per instance) learned and figured alike (not
    naming candidates)."""
    inputs = {
        "A48": np.array([i.a48 for i in instances]),
        "A8": np.array([i.a8 for i in instances]),
        "S": np.array([scale.features(i.appearance) for i in instances]),
    }
    inputs["AS"] = np.hstack([inputs["A48"], inputs["S"]])
    inputs.update(extra or {})
    groups = np.array([i.object for i in instances])
    models, accuracy = {}, {}
    targets = {pair: np.array([i.adjectives[pair] for i in instances]) for pair in PAIRS}
    targets["noun"] = np.array([i.noun for i in instances])
    jobs, keys = [], []
    for target, y in targets.items():
        for source, x in inputs.items():
            name = model_name(source, target)
            key = f"{name}:{target}"
            if len(set(y)) < 2:  # a small preset may hold one side of a pair only
                accuracy[key] = Skipped(why=f"only {y[0]!r}")
                continue
            keys.append((key, name, target))
            jobs.append(delayed(model)(x, y, groups, folds, seed))
    done = parallel.run(jobs)
    for (key, name, target), (scores, grouped, fitted) in zip(keys, done, strict=True):
        accuracy[key] = WordFigure(
            model=name,
            target=target,
            avg=100 * float(np.mean(scores)),
            folds=[100 * s for s in scores],
            by_object=100 * float(np.mean(grouped)),
            by_object_folds=[100 * s for s in grouped],
        )
        models[key] = fitted
    adjective_protos = {}
    for source in ("A48", "A8"):  # every adjective seen, over the instances it names
        values = np.concatenate([inputs[source]] * len(PAIRS))
        labels = np.concatenate([targets[pair] for pair in PAIRS])
        names = [f"{source}_{k}" for k in range(values.shape[1])]
        adjective_protos[source] = prototypes.build(values, labels, names, "adjective", seed=seed)
    return models, accuracy, adjective_protos, inputs["S"], targets["noun"]
