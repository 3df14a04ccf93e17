"""The concept learners' naming on small data whose answers are known: prototype strings
and their symbols, the three distances, the word models and the naming model's choice."""

from __future__ import annotations

import numpy as np
import pytest

from core import distances
from services.concept import prototypes, words
from tests.unit.test_concept import blobs

# --- prototypes and distances ---------------------------------------------------------------


def test_symbols_by_rule():
    assert prototypes.symbol(0.0, 0.0, 0.05) == "0"
    assert prototypes.symbol(0.4, 0.01, 0.05) == "+"
    assert prototypes.symbol(-0.4, 0.01, 0.05) == "-"
    assert prototypes.symbol(0.1, 0.09, 0.05) == "*"
    centres = np.array([[0.5, 0.45], [0.0, 0.0], [0.9, 0.2]])  # (mean, s)
    assert prototypes.rank_symbols(centres, "adjective") == ["*", "-", "+"]
    assert prototypes.rank_symbols(centres, "noun") == ["*", "0", "+"]


def test_adjective_prototypes_name_probabilities_on_their_own_scale():
    """Affordance probabilities as the SVMs give them (near 0 or 1 per object, most effects
    of a behavior 0 for every object): a feature nearly every 'heavy' object has (93 %)
    is consistently large, one half of them have is highly variant, one none has
    consistently small; 'light' the other way. (In units of the median spread, which the
    always-0 features make tiny, the highly variant and the consistently large were one.)"""
    rng = np.random.default_rng(0)
    n = 60

    def near(p):  # n objects, each 1 (with jitter) with probability p, else ~0
        return np.where(rng.random(n) < p, 0.97, 0.01) + 0.01 * rng.random(n)

    never = np.zeros((n, 24))
    heavy = np.column_stack([near(0.93), near(0.5), near(0.0)] * 4 + [never])
    light = np.column_stack([near(0.0), near(0.93), near(0.5)] * 4 + [never])
    x, y = np.vstack([heavy, light]), np.array(["heavy"] * n + ["light"] * n)
    p = prototypes.build(x, y, [f"p{i}" for i in range(36)], "adjective", seed=0)
    assert p.string("heavy")["all"] == "+*-" * 4 + "-" * 24
    assert p.string("light")["all"] == "-+*" * 4 + "-" * 24


G = 8  # features per group: MDL needs enough (mean, variance) points to pay for a cluster
NAMES = [f"{g}{i}" for g in "xyzn" for i in range(G)]


def effect_data(seed=0):
    """Two effect categories over 4 x G features: 'left' decreases the y features
    consistently, 'lift' increases the z ones; the n features are noise in 'left' only;
    the x features never change."""
    rng = np.random.default_rng(seed)
    n = 40
    zeros = np.zeros((n, G))
    left = np.hstack(
        [zeros, -0.5 + 0.02 * rng.normal(size=(n, G)), zeros, rng.uniform(-1, 1, (n, G))]
    )
    lift = np.hstack([zeros, zeros, 0.6 + 0.02 * rng.normal(size=(n, G)), zeros])
    return np.vstack([left, lift]), np.array(["left"] * n + ["lift"] * n)


def test_effect_prototype_strings_match_the_data():
    x, y = effect_data()
    p = prototypes.build(x, y, NAMES, "effect", seed=0)
    assert p.string("left")["all"] == "0" * G + "-" * G + "0" * G + "*" * G
    assert p.string("lift")["all"] == "0" * G + "0" * G + "+" * G + "0" * G
    assert list(p.consistent("left")) == [True] * 3 * G + [False] * G
    assert p.string("left", {"y": ("y0", "y1"), "n": "n"}) == {"y": "--", "n": "*" * G}


def test_the_three_distances_on_known_values():
    means = np.array([[0.0, 0.0], [1.0, 1.0]])
    variances = np.array([[1.0, 4.0], [0.25, 1.0]])
    f = np.array([1.0, 2.0])
    d_pm = distances.distances(f, "d_pm", means, variances)  # sum of z^2 + log s
    assert d_pm == pytest.approx([1.0 + 1.0 + np.log(4.0), 0.0 + 1.0 + np.log(0.25)])
    mask = np.array([[True, False], [False, True]])  # the '*' features: the background
    mu, var = distances.background(means, variances)
    assert mu == pytest.approx([0.5, 0.5]) and var == pytest.approx([0.625 + 0.25, 2.5 + 0.25])
    bg = (f - mu) ** 2 / var + np.log(var)
    assert distances.distances(f, "d_mm", means, variances, mask) == pytest.approx(
        [1.0 + bg[1], bg[0] + 1.0]
    )
    members = [np.array([[0.0, 0.0], [1.0, 2.0]]), np.array([[3.0, 2.0]])]
    assert distances.distances(f, "d_e", means, variances, members=members) == pytest.approx(
        [0.0, 2.0]
    )
    with pytest.raises(ValueError, match="one of"):
        distances.distances(f, "d_x", means, variances)


def test_modified_mahalanobis_ignores_inconsistent_features():
    """An instance of 'left' whose noisy features are far off: d_mm (which scores the '*'
    features under the background) still finds 'left'."""
    x, y = effect_data()
    p = prototypes.build(x, y, NAMES, "effect", seed=0)
    f = np.array([0.0] * G + [-0.5] * G + [0.0] * G + [0.9, -0.9] * (G // 2))
    k_pm, _ = distances.nearest(f, "d_pm", p.means, p.variances)
    k, _ = distances.nearest(f, "d_mm", p.means, p.variances, p.symbols != "*")
    assert p.categories[k] == "left"
    assert p.categories[k_pm] == "left"  # here d_pm agrees


def test_distances_compare_categories_with_different_numbers_of_star_features():
    """Two categories: 'wide' is '*' on 18 of 20 features (a knocked object: anything
    goes; still on the other two), 'slide' moves feature 0 by +0.3 and is consistent
    everywhere. A clear slide, judged by the bare sum of z^2 over each category's
    consistent features, went to 'wide' (two terms against twenty); the Gaussian distances
    keep it a slide."""
    rng = np.random.default_rng(0)
    slide = rng.normal(0, 0.01, (200, 20))
    slide[:, 0] += 0.3
    wide = rng.normal(0, 0.3, (200, 20))
    wide[:, 10:12] = rng.normal(0, 0.01, (200, 2))
    means = np.array([slide.mean(0), wide.mean(0)])
    variances = np.array([slide.var(0), wide.var(0)])
    consistent = np.array([[True] * 20, [False] * 10 + [True, True] + [False] * 8])
    probe = rng.normal(0, 0.01, 20)
    probe[0] += 0.3
    bare = [
        ((probe - m) ** 2 / v)[c].sum()
        for m, v, c in zip(means, variances, consistent, strict=True)
    ]
    assert np.argmin(bare) == 1  # the old rule's mistake, on this data
    for kind in ("d_mm", "d_pm"):
        k, _ = distances.nearest(probe, kind, means, variances, consistent, [slide, wide])
        assert k == 0, kind


# --- words ----------------------------------------------------------------------------------


def test_word_svm_learns_a_separable_adjective_and_names_its_models():
    x, y = blobs([[0.0, 0.0], [1.0, 1.0]], n=30, spread=0.1)
    labels = np.where(y == 0, "short", "tall")
    assert np.mean(words.cross_validate(x, labels, folds=5)) >= 0.95
    model = words.fit_svm(x, labels)
    label, confidence, proba = words.predict(model, [1.0, 1.0])
    assert label == "tall" and confidence > 0.5 and set(proba) == {"short", "tall"}
    assert words.model_name("A48", "edgy-round") == "A48-AL"
    assert words.model_name("S", "noun") == "SNL"
    assert words.model_name("AS", "noun") == "AS-NL"


def test_the_naming_model_is_the_first_by_object_and_its_figure_is_held_out():
    from bus_schema.concept import Skipped, WordFigure

    def row(folds):
        return WordFigure(model="", target="noun", avg=0.0, folds=[],
                          by_object=float(np.mean(folds)), by_object_folds=folds)  # fmt: skip

    accuracy = {
        "A48-NL:noun": row([50.0, 60.0, 40.0]),
        "A8-NL:noun": row([30.0, 30.0, 30.0]),
        "SNL:noun": row([90.0, 100.0, 80.0]),
        "AS-NL:noun": row([100.0, 70.0, 90.0]),  # the same mean as SNL: the tie goes to S
    }
    chosen, held = words.choose({**accuracy, "A48M-NL:noun": Skipped(why="only 'box'")}, "noun")
    assert chosen == "SNL"
    # fold 1: chosen on folds 0, 2 (S 85, AS 95): AS's 70; folds 0, 2: S's 90 and 80
    assert held == pytest.approx((90.0 + 70.0 + 80.0) / 3)
    assert words.choose({}, "noun") == (None, None)


def test_consistent_moves_keep_their_sign_beside_inconsistent_effects():
    """Effect-like data in the proportions of a run: a move's y changes by 26 % of the range
    with a spread of 3-6 % (and 6 histogram bins by 10 %), a knocked object's by anything;
    20 histogram bins jitter. With
    Algorithm 1's four clusters the moves are '-' / '+' on y and knocked is '*'. (On the
    thesis-size run RGNG's MDL chose two clusters and merged the moves with the inconsistent
    changes: ``prototypes.CLUSTERS``.)"""
    rng = np.random.default_rng(0)
    names = ["x", "y"] + [f"h{k}" for k in range(20)]
    blocks, labels = [], []
    for label, n, y_mean, y_sd, x_sd in (
        ("no-change", 400, 0.0, 0.001, 0.003),
        ("left", 150, -0.26, 0.03, 0.05),
        ("right", 150, 0.26, 0.06, 0.07),
        ("knocked", 40, 0.0, 0.19, 0.1),
    ):
        v = rng.normal(0, 0.1 if label == "knocked" else 0.01, (n, 22))  # a fallen object's
        v[:, 0] = rng.normal(0.5 if label == "knocked" else 0.0, x_sd, n)  # surfaces all change
        v[:, 1] = rng.normal(y_mean, y_sd, n)
        if label in ("left", "right"):  # a slid object shows the camera another face
            v[:, 2:8] += np.sign(y_mean) * 0.1
        blocks.append(v)
        labels += [label] * n
    p = prototypes.build(np.vstack(blocks), np.array(labels), names, "effect", seed=0)
    assert p.clusters.k == prototypes.CLUSTERS["effect"] == 4
    y = names.index("y")
    assert p.symbols[p.categories.index("left"), y] == "-"
    assert p.symbols[p.categories.index("right"), y] == "+"
    assert p.symbols[p.categories.index("knocked"), y] == "*"
    assert p.symbols[p.categories.index("no-change"), y] == "0"
