"""The verb concepts' learners (thesis 3.4-3.5): the modified SOM's inputs, jobs and
figures per type, the SVL baseline's folds, and the distances' accuracy; ``learn`` runs
them as the first stages of a run's pass."""

from __future__ import annotations

import numpy as np
from sklearn.model_selection import StratifiedKFold

from bus_schema.sim import EFFECTS
from core import distances, relief
from core.parallel import delayed
from services.concept import prototypes, som, words

SURFACES = ("azimuth", "zenith", "curv_min", "curv_max", "shape_index")


def family(name: str) -> str:
    """A feature's family: its surface (``SURFACES``: 20 bins and 5 statistics), ``pos``
    (x, y, z), ``dim`` (x, y, z), or the feature itself (theta, presence)."""
    for stem in (*SURFACES, "pos", "dim"):
        if name.startswith(stem + "_"):
            return stem
    return name


def family_weights(names: list[str]) -> np.ndarray:
    """The effect features' weights in every SOM (METHOD.md's reading: one stated rule for
    all types): a feature of a family of k features weighs 1/sqrt(k), so each family has
    the same squared length whatever its size, and the 125 surface slots do not drown the
    3 position changes the effect words are about. Chosen on synthetic effects (the
    labels in a few position slots, noise in the surfaces; tests/unit/test_concept.py)
    before the run's accuracy was looked at: of none, 1/k and 1/sqrt(k) it gave the best
    Type-0 maps of every kind on the harder set."""
    sizes: dict[str, int] = {}
    for name in names:
        sizes[family(name)] = sizes.get(family(name), 0) + 1
    return np.array([1.0 / np.sqrt(sizes[family(n)]) for n in names])


def som_inputs(
    effects: np.ndarray,
    labels: np.ndarray,
    presence: int,
    language: bool,
    weights: np.ndarray | None = None,
):
    """SOM input rows: continuous effects shifted to [0, 1] and weighted (``weights``, one
    per feature; ``family_weights``), the presence change raw, and the label index last
    when ``language``."""
    x = (effects + 1.0) / 2.0
    if weights is not None:
        x = x * weights
    x[:, presence] = effects[:, presence]
    if language:
        x = np.column_stack([x, [EFFECTS.index(lab) for lab in labels]])
    return x


def verb_jobs(
    effects, labels, presence: int, weights, *, trials: int, epochs: int, seed: int
) -> list:
    """The SOM jobs: Types I-III with the language feature, then the same maps without it
    (Type-0), then the ablation (Type-I as printed, with language), the best of ``trials``
    seeded maps each."""
    truth = np.array([EFFECTS.index(lab) for lab in labels])
    jobs = []
    for language, kinds in ((True, som.KINDS), (False, som.KINDS), (True, som.ABLATIONS)):
        x = som_inputs(effects, labels, presence, language=language, weights=weights)
        for kind in kinds:
            jobs.append(delayed(som.best_of_trials)(
                kind, x, truth, n_labels=len(EFFECTS), discrete=(presence,), language=language,
                trials=trials, epochs=epochs, seed=seed,
            ))  # fmt: skip
    return jobs


def verb_results(results: list, effects, labels, presence: int, weights):
    """The SOM figures per type and the best map of each type with language, from the
    results of ``verb_jobs`` (in its order)."""
    truth = np.array([EFFECTS.index(lab) for lab in labels])
    out, maps = {}, {}
    x = som_inputs(effects, labels, presence, language=True, weights=weights)
    kinds = som.KINDS + som.ABLATIONS
    with_language = [*results[:3], *results[6:]]
    for kind, (best, score, scores) in zip(kinds, with_language, strict=True):
        out[f"Type-{kind}"] = {
            "accuracy": 100 * score,
            "effect_only": 100 * som.accuracy(best, x, truth, use_language=False),
            "trials": [100 * s for s in scores],
        }
        maps[f"Type-{kind}"] = best
    type0 = zip(som.KINDS, results[3:6], strict=True)
    score, kind, scores = max((score, kind, scores) for kind, (_, score, scores) in type0)
    out["Type-0"] = {"accuracy": 100 * score, "kind": kind, "trials": [100 * s for s in scores]}
    return out, maps


def svl_jobs(effects, labels, folds: int, seed: int) -> list:
    """SVL (thesis 3.5): ReliefF on the effects -> the features of weight > 0 -> one
    multi-class SVM, C and gamma by an inner search; one job per stratified fold, each
    its fold's accuracy. Predictions only, so no probability calibration."""
    labels = np.asarray(labels)
    splitter = StratifiedKFold(folds, shuffle=True, random_state=seed)
    return [delayed(_svl_fold)(effects, labels, train, test, seed)
            for train, test in splitter.split(effects, labels)]  # fmt: skip


def _svl_fold(effects, labels, train, test, seed: int) -> float:
    selected = relief.selection(effects[train], labels[train])
    x = effects[train][:, selected]
    predicted = words.predict_fold(x, labels[train], effects[test][:, selected], seed)
    return float(np.mean(predicted == labels[test]))


def distance_accuracy(effects, labels, names, *, folds: int, seed: int) -> dict[str, float]:
    """5-fold accuracy of categorising effects by each distance (prototypes from the other
    folds; d_e's exemplars are the other folds' instances). In this process: as parallel
    jobs the folds took longer (docs/results.md, "Measurements behind the code")."""
    labels = np.asarray(labels)
    splitter = StratifiedKFold(folds, shuffle=True, random_state=seed)
    each = [_distance_fold(effects, labels, names, train, test, seed)
            for train, test in splitter.split(effects, labels)]  # fmt: skip
    right = {k: sum(fold[k] for fold in each) for k in distances.DISTANCES}
    return {k: 100 * v / len(labels) for k, v in right.items()}


def _distance_fold(effects, labels, names, train, test, seed: int) -> dict[str, int]:
    p = prototypes.build(effects[train], labels[train], names, "effect", seed=seed)
    members = [effects[train][labels[train] == c] for c in p.categories]
    mask = p.symbols != "*"
    right = {k: 0 for k in distances.DISTANCES}
    for i in test:
        for kind in distances.DISTANCES:
            k, _ = distances.nearest(effects[i], kind, p.means, p.variances, mask, members)
            right[kind] += int(p.categories[k] == labels[i])
    return right
