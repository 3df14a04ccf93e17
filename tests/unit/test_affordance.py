"""Affordance learning on small real data whose answer is known."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from core import relief
from core.experience import TruePose, Truth
from core.features import LAYOUT
from core.relief import selection as relief_selection
from services.affordance.model import (
    EFFECTS,
    GEOMETRY,
    affordance_vectors,
    candidates,
    cross_validate,
    fit_behavior,
)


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
    many48, many8 = affordance_vectors(models, x[:5])  # a row per object, as predict_many
    assert many48.shape == (5, 16) and many8.shape == (5, 8)
    for k in range(5):
        one48, one8 = affordance_vectors(models, x[k])
        assert np.allclose(many48[k], one48) and np.allclose(many8[k], one8)


def test_feature_selections():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(40, len(LAYOUT)))
    y = np.where(x[:, LAYOUT.index("dim_z")] > 0, "knocked", "moved-left")
    geometry = fit_behavior(x, y, selection="geometry")
    assert [LAYOUT[i] for i in geometry.selected] == list(GEOMETRY)
    assert len(fit_behavior(x, y, selection="all").selected) == len(LAYOUT)
    with pytest.raises(ValueError, match="selection"):
        fit_behavior(x, y, selection="magic")


def test_the_number_of_ranked_features_is_chosen_inside_the_training_data():
    """Two features decide, 60 are noise: the inner cross-validation keeps few of the
    ReliefF ranking, and the held-out accuracy holds."""
    rng = np.random.default_rng(3)
    x = rng.normal(size=(200, 62))
    y = np.where(x[:, 7] + x[:, 40] > 0, "moved-left", "no-change")
    model = fit_behavior(x[:150], y[:150], seed=0)
    assert model.params["keep"] <= 16 and {7, 40} <= set(model.selected.tolist())
    assert np.mean(model.predict(x[150:]) == y[150:]) > 0.85
    assert set(model.params) == {"features", "keep", "svc__C", "svc__gamma"}


def test_the_box_is_a_candidate_when_reach_depends_on_x_and_y_together():
    """The label is a disc of reach in (x, y), the other 126 features noise: ReliefF,
    one feature at a time, need not rank x and y first, but the inner folds may choose
    the ranking with the box's pose and size put in, and the held-out accuracy holds."""
    rng = np.random.default_rng(5)
    x = rng.normal(size=(300, len(LAYOUT)))
    px, py = LAYOUT.index("pos_x"), LAYOUT.index("pos_y")
    y = np.where(np.hypot(x[:, px], x[:, py]) < 1.1, "pulled", "no-change")
    names = [name for name, _ in candidates(relief.ranking(x[:200], y[:200]), "relief")]
    assert "pose+size+top8" in names and "top8" in names
    model = fit_behavior(x[:200], y[:200], seed=0)
    assert {px, py} <= set(model.selected.tolist())
    assert np.mean(model.predict(x[200:]) == y[200:]) > 0.8


def test_folds_grouped_by_object_never_test_on_a_seen_object():
    """Each object's label is a coin toss remembered by its own feature value: plain folds
    recognise the object, folds grouped by object cannot."""
    rng = np.random.default_rng(0)
    objects = np.repeat([f"obj{k}" for k in range(20)], 8)
    codes = {f"obj{k}": rng.normal(size=6) for k in range(20)}
    label = {name: ("grasped" if k % 2 else "no-change") for k, name in enumerate(codes)}
    x = np.stack([codes[o] + 0.05 * rng.normal(size=6) for o in objects])
    y = np.array([label[o] for o in objects])
    plain = np.mean(cross_validate(x, y, folds=5, seed=0))
    grouped = np.mean(cross_validate(x, y, folds=5, seed=0, groups=objects))
    assert plain > 0.9 and grouped < 0.75


def test_the_learners_see_perceptions_features_and_nothing_of_the_truth():
    from services.affordance.predictors import training_data
    from services.affordance.store import Interaction

    rng = np.random.default_rng(0)

    def item(k: int, truth: Truth) -> Interaction:
        features = rng.normal(size=len(LAYOUT))
        return Interaction(run="r", object=f"o{k % 3}", placement=k, behavior="push-left",
                           seed=k, label="moved-left" if k % 2 else "no-change",
                           before=features, after=features, truth=truth,
                           samples=np.zeros((1, 8)))  # fmt: skip

    items = [
        item(k, Truth(before=TruePose(pos=[0.1 * k, 0, 0], orn=[0, 0, 0, 1]), reached=bool(k % 2)))
        for k in range(6)
    ]
    data, digest = training_data(items)
    x, y, objects, tools = data["push-left"]
    assert set(tools) == {""}  # the hand holds no tool
    assert x.shape == (6, len(LAYOUT)) and np.array_equal(x, [i.before for i in items])
    poisoned = [dataclasses.replace(i, truth=Truth(reached=True, noun="ball")) for i in items]
    assert training_data(poisoned)[1] == digest  # the truth changes nothing they see
    unseen = [*items, item(9, Truth(unseen=True))]
    assert len(training_data(unseen)[0]["push-left"][1]) == 6


def test_the_behaviors_keep_the_order_of_a48s_blocks_whatever_the_store_order():
    """The store gives interactions in key order (pull before top-grasp); A48's blocks are
    in ``BEHAVIORS`` order, the tool pushes after them."""
    from bus_schema.sim import BEHAVIORS, TOOL_BEHAVIORS
    from services.affordance.predictors import training_data
    from services.affordance.store import Interaction

    names = sorted([*BEHAVIORS, TOOL_BEHAVIORS[0]])
    items = [
        Interaction(run="r", object="o", placement=k, behavior=b, seed=k, label="no-change",
                    before=np.full(len(LAYOUT) * (2 if b in TOOL_BEHAVIORS else 1), k),
                    after=np.zeros(len(LAYOUT)), truth=Truth(),
                    samples=np.zeros((1, 8)))
        for k, b in enumerate(names)
    ]  # fmt: skip
    assert list(training_data(items)[0]) == [*BEHAVIORS, TOOL_BEHAVIORS[0]]
