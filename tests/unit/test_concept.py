"""The concept learners on small data whose answers are known: the modified SOM's rules,
RGNG's growth and MDL choice, the three distances, prototype naming, word models."""

from __future__ import annotations

import numpy as np
import pytest

from services.concept import distances, prototypes, som, words
from services.concept.rgng import description_length, rgng


def blobs(centres, n=60, spread=0.03, seed=0):
    rng = np.random.default_rng(seed)
    x = np.vstack([c + spread * rng.normal(size=(n, len(c))) for c in centres])
    y = np.repeat(np.arange(len(centres)), n)
    return x, y


# --- SOM ------------------------------------------------------------------------------------


def test_priming_gives_every_node_a_unique_language_value():
    m = som.SOM("II", n_labels=8, n_features=5, seed=3)
    assert sorted(m.weights[:, -1]) == list(range(8))
    assert ((m.weights[:, :-1] >= 0) & (m.weights[:, :-1] <= 1)).all()


def test_activations_follow_the_thesis_equations():
    m = som.SOM("I", n_labels=2, n_features=2, language=False, seed=0)
    m.weights[:] = [[0.2, 0.4], [0.5, 0.5]]
    v = np.array([0.3, 0.1])
    assert m.activation(v) == pytest.approx([abs(0.1 - 0.3), abs(-0.2 - 0.4)])  # |sum(v - w)|
    m.kind = "II"
    assert m.activation(v) == pytest.approx([0.01 + 0.09, 0.04 + 0.16])
    m.kind = "III"  # Minkowski of order f = 2 here: Euclidean
    assert m.activation(v) == pytest.approx(np.sqrt([0.10, 0.20]))


def test_discrete_distance_on_language_and_presence():
    m = som.SOM("II", n_labels=2, n_features=2, discrete=(1,), seed=0)
    m.weights[:] = [[0.5, 1.0, 0.0], [0.5, 0.0, 1.0]]
    v = np.array([0.5, 0.0, 1.0])  # presence 0 and language 1: node 1 matches both
    assert m.activation(v) == pytest.approx([2.0, 0.0])
    assert m.activation(v, use_language=False) == pytest.approx([1.0, 0.0])


def test_update_rule_and_neighbourhoods():
    m = som.SOM("II", n_labels=4, n_features=1, language=False, rows=1, seed=0)
    m.weights[:, 0] = [0.0, 0.0, 0.0, 0.0]
    y = m.neighbourhood(0, s_n=1.0)
    assert y == pytest.approx(np.exp(-np.array([0, 1, 4, 9]) / 1.0))  # exp(-beta^2 / s_n^2)
    m.kind = "I"
    assert m.neighbourhood(0, 1.0) == pytest.approx(np.exp(-np.arange(4) / (2 * np.sqrt(4))))
    m.kind = "II"
    m.fit(np.array([[1.0]]), epochs=1)  # one input: dw = alpha (v - w) y, s_n = 2 (4 x 1 grid)
    expected = 0.1 * np.exp(-np.array([0, 1, 4, 9]) / 4.0)
    assert m.weights[:, 0] == pytest.approx(expected)


def test_language_weight_is_the_value_won_most():
    m = som.SOM("II", n_labels=2, n_features=1, seed=0)
    m.weights[:] = [[0.0, 0.0], [1.0, 1.0]]
    inputs = np.array([[0.0, 1.0], [0.0, 1.0], [0.0, 0.0]])
    m.alpha = 0.0  # weights stay: node 0 wins every input, twice with label 1
    m.fit(inputs, epochs=1)
    assert m.weights[0, -1] == 1


def test_language_feature_makes_categories_match_the_labels():
    x, y = blobs([[0.2, 0.2], [0.8, 0.2], [0.5, 0.8]], spread=0.12)
    with_lang = np.column_stack([x, y])
    _, score, _ = som.best_of_trials("II", with_lang, y, n_labels=3, trials=3, epochs=10)
    _, score0, _ = som.best_of_trials("II", x, y, n_labels=3, language=False, trials=3, epochs=10)
    assert score >= 0.99
    assert 0.6 < score0 <= score  # without the labels the clusters are found, less exactly


def test_som_is_reproducible_with_a_seed():
    x, y = blobs([[0.2, 0.2], [0.8, 0.8]])
    a = som.SOM("III", n_labels=2, n_features=2, seed=5).fit(np.column_stack([x, y]), 3)
    b = som.SOM("III", n_labels=2, n_features=2, seed=5).fit(np.column_stack([x, y]), 3)
    assert np.array_equal(a.weights, b.weights)


# --- RGNG -----------------------------------------------------------------------------------


@pytest.mark.parametrize("k", [2, 3, 4])
def test_rgng_mdl_finds_the_number_of_clusters(k):
    rng = np.random.default_rng(k)
    centres = rng.uniform(-5, 5, (k, 2))
    while min(np.linalg.norm(a - b) for i, a in enumerate(centres) for b in centres[i + 1 :]) < 3:
        centres = rng.uniform(-5, 5, (k, 2))
    x, _ = blobs(centres, n=80, spread=0.3, seed=k)
    result = rgng(x, seed=1)
    assert result.k == k
    for c in centres:  # every true centre has a node near it
        assert np.min(np.linalg.norm(result.centres - c, axis=1)) < 0.5


def test_rgng_resists_outliers():
    x, _ = blobs([[0.0, 0.0], [4.0, 0.0]], n=100, spread=0.2)
    x = np.vstack([x, [[40.0, 40.0]]])  # one far outlier
    result = rgng(x, max_nodes=3, seed=0)
    near = [np.min(np.linalg.norm(result.centres - c, axis=1)) for c in ([0, 0], [4, 0])]
    assert max(near) < 0.5


def test_description_length_rewards_the_right_model():
    x, _ = blobs([[0.0, 0.0], [5.0, 5.0]], n=50, spread=0.1)
    z = (x - x.mean(0)) / x.std(0)
    right = np.array([z[:50].mean(0), z[50:].mean(0)])
    assert description_length(z, right, 0.1) < description_length(z, z.mean(0)[None], 0.1)


def test_rgng_rejects_too_little_data():
    with pytest.raises(ValueError, match="N >= 2"):
        rgng(np.zeros((1, 2)))


# --- prototypes and distances ---------------------------------------------------------------


def test_symbols_by_rule():
    assert prototypes.symbol(0.0, 0.0, "effect", 0.05) == "0"
    assert prototypes.symbol(0.4, 0.01, "effect", 0.05) == "+"
    assert prototypes.symbol(-0.4, 0.01, "effect", 0.05) == "-"
    assert prototypes.symbol(0.1, 0.09, "effect", 0.05) == "*"
    assert prototypes.symbol(0.9, 0.001, "adjective", 0.2) == "+"
    assert prototypes.symbol(0.05, 0.001, "adjective", 0.2) == "-"
    assert prototypes.symbol(0.5, 0.16, "adjective", 0.2) == "*"
    assert prototypes.symbol(0.01, 0.0, "noun", 0.05) == "0"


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
    d_pm = distances.distances(f, "d_pm", means, variances)
    assert d_pm == pytest.approx([1.0 + 1.0, 0.0 + 1.0])
    mask = np.array([[True, False], [False, True]])  # drop the '*' features
    assert distances.distances(f, "d_mm", means, variances, mask) == pytest.approx([1.0, 1.0])
    members = [np.array([[0.0, 0.0], [1.0, 2.0]]), np.array([[3.0, 2.0]])]
    assert distances.distances(f, "d_e", means, variances, members=members) == pytest.approx(
        [0.0, 2.0]
    )
    with pytest.raises(ValueError, match="one of"):
        distances.distances(f, "d_x", means, variances)


def test_modified_mahalanobis_ignores_inconsistent_features():
    """An instance of 'left' whose noisy feature is far off: d_pm is pulled by it, d_mm
    (which skips the '*' feature) still finds 'left'."""
    x, y = effect_data()
    p = prototypes.build(x, y, NAMES, "effect", seed=0)
    f = np.array([0.0] * G + [-0.5] * G + [0.0] * G + [0.9, -0.9] * (G // 2))
    k_pm, _ = distances.nearest(f, "d_pm", p.means, p.variances)
    k, d = distances.nearest(f, "d_mm", p.means, p.variances, p.symbols != "*")
    assert p.categories[k] == "left"
    assert d[p.categories.index("left")] < 1.0
    assert p.categories[k_pm] == "left"  # here d_pm agrees; the noise costs it, though:
    assert distances.distances(f, "d_pm", p.means, p.variances)[k] > d[k]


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
