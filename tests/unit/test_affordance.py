"""Affordance learning on small real data whose answer is known."""

from __future__ import annotations

import numpy as np
import pytest

from services.affordance.model import (
    EFFECTS,
    GEOMETRY,
    affordance_vectors,
    cross_validate,
    fit_behavior,
    relief_selection,
)
from services.perception.features import LAYOUT


def pushes(n: int = 60, seed: int = 0):
    """Tall objects are knocked, short ones move left; feature 2 is the height, 0-1 noise."""
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, 6))
    x[:, 2] = rng.uniform(0.02, 0.25, n)
    y = np.where(x[:, 2] > 0.12, "knocked", "moved-left")
    return x, y


def test_relief_keeps_the_feature_that_decides():
    x, y = pushes()
    assert 2 in relief_selection(x, y)


def test_svm_predicts_the_effect_with_probabilities():
    x, y = pushes()
    model = fit_behavior(x, y, seed=0)
    tall, short = x[0].copy(), x[0].copy()
    tall[2], short[2] = 0.22, 0.04
    p = model.probabilities(np.stack([tall, short]))
    assert p.shape == (2, 8) and np.allclose(p.sum(axis=1), 1.0)
    assert EFFECTS[p[0].argmax()] == "knocked" and EFFECTS[p[1].argmax()] == "moved-left"


def test_cross_validation_is_accurate_and_seeded():
    x, y = pushes(150)
    scores = cross_validate(x, y, folds=5, seed=1)
    assert len(scores) == 5 and np.mean(scores) > 0.9
    assert scores == cross_validate(x, y, folds=5, seed=1)


def test_a_behavior_with_one_effect_and_the_affordance_vectors():
    x, y = pushes()
    models = {
        "push-left": fit_behavior(x, y),
        "top-grasp": fit_behavior(x, np.full(len(x), "no-change")),
    }
    a48, a8 = affordance_vectors(models, x[0])
    assert a48.shape == (16,) and a8.shape == (8,)
    assert a48[8 + EFFECTS.index("no-change")] == 1.0
    assert np.allclose(a8, np.maximum(a48[:8], a48[8:]))


def test_feature_selections():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(40, len(LAYOUT)))
    y = np.where(x[:, LAYOUT.index("dim_z")] > 0, "knocked", "moved-left")
    geometry = fit_behavior(x, y, selection="geometry")
    assert [LAYOUT[i] for i in geometry.selected] == list(GEOMETRY)
    assert len(fit_behavior(x, y, selection="all").selected) == len(LAYOUT)
    with pytest.raises(ValueError, match="selection"):
        fit_behavior(x, y, selection="magic")
