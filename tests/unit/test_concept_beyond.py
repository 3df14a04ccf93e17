"""The concept learners beyond the thesis (its 5.1) on small synthetic data with known
answers: relative adjectives from pairs, the words' one place, adverbs per behavior."""

from __future__ import annotations

import numpy as np
import pytest

from bus_schema.concept import AdverbSkipped


def test_relative_adjectives_rank_pairs_and_hold_on_novel_pairs():
    """Twelve objects, four instances each: height is what dim_z perceives (with noise),
    width what dim_x does; the ranking model answers pairs of objects it never saw."""
    from services.concept import relative

    rng = np.random.default_rng(0)
    names = ["pos_x", "pos_y", "pos_z", "dim_x", "dim_y", "dim_z", "other"]
    shapes = ["box", "cylinder"] * 6
    heights = np.linspace(0.04, 0.20, 12)
    widths = rng.permutation(np.linspace(0.03, 0.12, 12))
    truth = {f"o{k}": (shapes[k], (widths[k], widths[k] + 0.01, heights[k])) for k in range(12)}
    objects = np.array([f"o{k}" for k in range(12) for _ in range(4)])
    app = rng.random((48, len(names)))
    app[:, 5] = np.repeat(heights, 4) + 0.002 * rng.normal(size=48)  # dim_z
    app[:, 3] = np.repeat(widths, 4) + 0.002 * rng.normal(size=48)  # dim_x
    a48 = np.zeros((48, 4))
    a48[:, 0] = np.repeat([s != "box" for s in shapes], 4)  # round things roll
    models, results = relative.learn(a48, app, names, objects, truth, seed=0)
    for pair in ("short-tall", "thin-thick", "edgy-round"):
        assert results.pairs[pair]["AS"].novel_pairs >= 95.0, (pair, results.pairs[pair])
        assert results.pairs[pair]["AS"].novel_tested > 0
    ps = relative.pairs(objects, np.repeat(heights, 4), "short-tall", 0)
    assert np.all(objects[ps.first] != objects[ps.second])  # never an object with itself
    gap = np.abs(np.repeat(heights, 4)[ps.first] - np.repeat(heights, 4)[ps.second])
    assert gap.min() >= relative.MARGIN
    x = (app[ps.first] - app[ps.second])[:5]
    model = models["short-tall"]["P"]
    assert np.allclose(relative.more(model, x) + relative.more(model, -x), 1.0)  # a swap
    with pytest.raises(ValueError, match="no relative adjective"):
        relative.degree("heavy-light", "box", (0.1, 0.1, 0.1))


def test_the_words_see_every_object_at_one_place():
    from core.features import LAYOUT
    from services.concept.learn import WORD_POSE, word_view

    names = list(LAYOUT)
    features = np.arange(len(names), dtype=float)
    seen = word_view(features, names, {"pos_x": -0.35, "pos_y": 0.02})
    assert set(WORD_POSE) == {"pos_x", "pos_y"}
    assert seen[names.index("pos_x")] == -0.35 and seen[names.index("pos_y")] == 0.02
    others = [k for k, n in enumerate(names) if n not in WORD_POSE]
    assert np.array_equal(seen[others], features[others])  # size, shape, height kept
    assert features[names.index("pos_x")] == names.index("pos_x")  # the input untouched


def test_adverbs_are_learned_per_behavior_beside_chance_and_the_appearance_alone():
    """Twelve objects: the round ones (feature 0) roll, the rest slide; a push-left moves
    what stands right of centre (feature 1) far, a pull moves everything a short way. The
    per-behavior models must get both, the baseline without the behavior cannot get
    near/far for both behaviors at once."""
    from core import motion
    from core.experience import Interaction, Truth
    from services.concept import adverbs

    rng = np.random.default_rng(0)
    catalogue = {f"o{k}": ("sphere" if k % 2 else "box", (0.06, 0.06, 0.08)) for k in range(12)}
    items = []
    for k in range(12):
        for placement in range(6):
            side = placement % 2
            for behavior, label in (("push-left", "moved-left"), ("pull", "pulled")):
                far = behavior == "push-left" and side == 1
                d = np.linspace(0, 0.18 if far else 0.08, 30)
                turn = d / 0.04 if k % 2 else np.zeros_like(d)
                samples = np.column_stack([np.arange(30) / 30, d, np.zeros((30, 2)),
                                           np.sin(turn / 2), np.zeros((30, 2)),
                                           np.cos(turn / 2)])  # fmt: skip
                before = np.array([k % 2, side, rng.random()]) + 0.05 * rng.normal(size=3)
                items.append(Interaction("r", f"o{k}", placement, behavior, 0, label,
                                         before, before, Truth(), samples))  # fmt: skip
    items.append(
        Interaction(
            "r", "o0", 9, "push-left", 0, "no-change", before, before, Truth(), np.zeros((30, 8))
        )
    )  # fmt: skip  (no move: no adverb)
    found = adverbs.examples(items, catalogue)
    assert len(found) == 12 * 6 * 2
    said = {(items[k].object, items[k].behavior, items[k].placement): a for k, a in found}
    assert said[("o1", "push-left", 1)] == {
        "near-far": "far", "sliding-rolling": "rolling", "smoothly-jerkily": "smoothly"
    }  # fmt: skip
    x = np.array([i.before for i in items])
    models, results = adverbs.learn(items, found, {"A48": x[:, :1], "S": x}, seed=0)
    left, pull = results.behaviors["push-left"], results.behaviors["pull"]
    near_far = left["near-far"].models
    assert near_far["S"].avg >= 95.0 and left["near-far"].chance == 50.0
    assert left["sliding-rolling"].models["S"].by_object >= 95.0  # objects it never saw
    assert near_far["S"].avg > near_far[adverbs.BASELINE].avg
    assert pull["near-far"].why.startswith("0 examples")  # all near
    assert isinstance(left["smoothly-jerkily"], AdverbSkipped)
    assert "smoothly-jerkily" not in models["push-left"]
    assert near_far["A48"].avg < 75.0  # feature 0 alone says nothing of the side
    guess = adverbs.predict(models, "push-left", {"A48": x[1, :1], "S": x[1]})
    assert set(guess) == {"near-far", "sliding-rolling"}
    assert guess["sliding-rolling"]["S"]["label"] in motion.WORDS["sliding-rolling"]
    assert adverbs.predict(models, "push-right", {"S": x[1]}) == {}
