"""core/svm.py's search against GridSearchCV over the same pipeline: the same choice, the
same fitted model, on data with classes that overlap (where C and gamma matter)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from sklearn.model_selection import GridSearchCV, StratifiedKFold
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from core import svm

GRID = {"svc__C": [1.0, 10.0, 100.0, 1000.0], "svc__gamma": ["scale", 0.01, 0.1, 1.0]}


def effects(n: int, seed: int):
    """Three effects decided by two of eight features, with label noise; features on
    different scales (as perception's are)."""
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, 8)) * np.array([1, 10, 0.01, 1, 5, 0.1, 1, 2])
    score = x[:, 0] + 0.3 * x[:, 1]
    y = np.where(score > 1.0, "pulled", np.where(score < -1.0, "knocked", "no-change"))
    flip = rng.random(n) < 0.1
    y[flip] = rng.choice(["pulled", "knocked", "no-change"], flip.sum())
    return x, y


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_search_chooses_what_grid_search_chooses(seed):
    x, y = effects(150, seed)
    sets = [np.array([0, 1]), np.array([1, 0, 4]), np.arange(8)]
    cv = StratifiedKFold(3, shuffle=True, random_state=seed)
    found = svm.search(x, y, GRID, list(cv.split(x, y)), seed, sets)
    for columns, (params, score) in zip(sets, found, strict=True):
        pipeline = make_pipeline(StandardScaler(), SVC(random_state=seed))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            reference = GridSearchCV(pipeline, GRID, cv=cv).fit(x[:, columns], y)
        assert params == reference.best_params_
        assert score == reference.best_score_  # the same number, not a close one
        fitted = svm.fit(x[:, columns], y, params, seed, probability=False)
        mine = fitted.decision_function(x[:, columns])
        theirs = reference.best_estimator_.decision_function(x[:, columns])
        assert np.array_equal(mine, theirs)


def test_ties_go_to_the_first_candidate_in_grid_order():
    x = np.tile(np.array([[0.0], [1.0]]), (30, 1))  # two separable points: every C, gamma ties
    y = np.tile(np.array(["a", "b"]), 30)
    cv = StratifiedKFold(3, shuffle=True, random_state=0)
    ((params, score),) = svm.search(x, y, GRID, list(cv.split(x, y)), 0)
    assert params == {"svc__C": 1.0, "svc__gamma": "scale"} and score == 1.0
    assert svm.candidates(GRID)[:2] == [
        {"svc__C": 1.0, "svc__gamma": "scale"},
        {"svc__C": 1.0, "svc__gamma": 0.01},
    ]


def test_nan_features_are_refused_by_name():
    x, y = effects(30, 0)
    x[3, 2] = np.nan
    cv = StratifiedKFold(3, shuffle=True, random_state=0)
    with pytest.raises(ValueError, match="NaN"):
        svm.search(x, y, GRID, list(cv.split(x, y)), 0)


def test_the_words_fit_is_grid_searchs_with_probabilities():
    """words.fit_svm searched once with Platt scaling on every candidate; the choice and the
    refitted model's probabilities do not depend on it (LibSVM's decision is the same)."""
    from services.concept.words import GRID as WORDS_GRID
    from services.concept.words import fit_svm

    x, y = effects(120, 3)
    pipeline = make_pipeline(StandardScaler(), SVC(probability=True, random_state=3))
    cv = StratifiedKFold(3, shuffle=True, random_state=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        reference = GridSearchCV(pipeline, WORDS_GRID, cv=cv).fit(x, y).best_estimator_
    mine = fit_svm(x, y, seed=3)
    assert mine.get_params()["svc__C"] == reference.get_params()["svc__C"]
    assert mine.get_params()["svc__gamma"] == reference.get_params()["svc__gamma"]
    assert np.array_equal(mine.predict_proba(x), reference.predict_proba(x))


def test_fits_on_threads_give_the_numbers_they_give_in_turn():
    """LibSVM's random stream is one per process: Platt scaling's folds draw from it and
    every fit reseeds it. Fits with probabilities on threads beside searches must still
    give the probabilities each gives alone (core.svm.STREAM keeps them apart)."""
    from core import parallel

    data = [effects(150, seed) for seed in range(4)]
    cv = StratifiedKFold(3, shuffle=True, random_state=0)

    def job(x, y, seed):
        ((params, _),) = svm.search(x, y, GRID, list(cv.split(x, y)), seed)
        return svm.fit(x, y, params, seed, probability=True).predict_proba(x)

    alone = [job(x, y, seed) for seed, (x, y) in enumerate(data)]
    calls = [parallel.delayed(job)(x, y, seed) for seed, (x, y) in enumerate(data)] * 2
    threaded = parallel.run(calls)
    for k, out in enumerate(threaded):
        assert np.array_equal(out, alone[k % len(data)])


def test_one_odd_label_leaves_the_inner_search_in_place():
    x, y = effects(150, 0)
    common = svm.inner_splits(x, y, seed=0)
    y_odd = y.copy()
    y_odd[7] = "moved-left"  # one row of a fourth effect, as MuJoCo's top-grasp had
    odd = svm.inner_splits(x, y_odd, seed=0)
    assert len(common) == len(odd) == 3
    assert sum(7 in test for _, test in odd) == 1  # the odd row is tested in one fold
    assert svm.inner_splits(x[:2], np.array(["a", "b"]), seed=0) == []  # no class of two


def test_an_affordance_model_with_one_odd_label_is_still_searched():
    from services.affordance.model import fit_behavior

    x, y = effects(150, 1)
    y[3] = "moved-left"
    model = fit_behavior(x, y, seed=0, selection="all", probability=False)
    assert model.params and model.params["keep"] == 8  # a search chose; not the defaults
