"""The concept learners on small data whose answers are known: the modified SOM's rules
(and the feature families' weights its inputs get), RGNG's growth and MDL choice. The
prototypes, distances and word models: tests/unit/test_prototypes.py."""

from __future__ import annotations

import numpy as np
import pytest

from services.concept import som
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
    assert m.activation(v) == pytest.approx([0.1 + 0.3, 0.2 + 0.4])  # city-block sum |v - w|
    m.kind = "I-sum"  # the printed Eq. 3.1's magnitude, the ablation: |sum(v - w)|
    assert m.activation(v) == pytest.approx([abs(0.1 - 0.3), abs(-0.2 - 0.4)])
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
    # one input: dw = alpha (v - w) y, s_n = 2 (4 x 1 grid)
    m.fit(np.array([[1.0]]), epochs=1, init=False)
    expected = 0.1 * np.exp(-np.array([0, 1, 4, 9]) / 4.0)
    assert m.weights[:, 0] == pytest.approx(expected)


def test_language_weight_is_the_value_won_most():
    m = som.SOM("II", n_labels=2, n_features=1, seed=0)
    m.weights[:] = [[0.0, 0.0], [1.0, 1.0]]
    inputs = np.array([[0.0, 1.0], [0.0, 1.0], [0.0, 0.0]])
    m.alpha = 0.0  # weights stay: node 0 wins every input, twice with label 1
    m.fit(inputs, epochs=1, init=False)
    assert m.weights[0, -1] == 1
    assert m.weights[1, -1] == 1  # node 1 won nothing: it keeps its value


def test_nodes_start_at_the_data_presence_included():
    rng = np.random.default_rng(0)
    x = np.column_stack([0.5 + 0.01 * rng.normal(size=(40, 3)), np.zeros(40), np.arange(40) % 4])
    m = som.SOM("II", n_labels=4, n_features=4, discrete=(3,), seed=1).initialise(x)
    assert (m.weights[:, 3] == 0).all()  # every input's presence change is 0: so is every node's
    assert np.abs(m.weights[:, :3] - 0.5).max() < 0.05  # at an input, not uniform in [0, 1]
    for node in range(4):  # at an input of its own label
        assert any((x[x[:, -1] == m.weights[node, -1]] == m.weights[node]).all(axis=1))


def synthetic_effects(seed, n=1200, f=40, k=8):
    """Effect-like data whose categories are known: no-change 40 %, seven changes of 2-3
    features each by +/- 0.4, half the features noisy like histograms, the last category's
    presence change -1 (it vanished); continuous columns shifted to [0, 1] as the SOM sees."""
    rng = np.random.default_rng(seed)
    y = rng.choice(k, size=n, p=[0.4] + [0.6 / (k - 1)] * (k - 1))
    centres = np.zeros((k, f))
    for c in range(1, k):
        idx = rng.choice(f, 3, replace=False)
        centres[c, idx] = rng.choice([-0.4, 0.4], 3)
    x = centres[y] + rng.normal(0, 0.05, (n, f))
    x[:, f // 2 :] += rng.normal(0, 0.15, (n, f - f // 2))
    x = np.clip((x + 1) / 2, 0, 1)
    x[:, 0] = -(y == k - 1).astype(float)
    return np.column_stack([x, y]), y


@pytest.mark.parametrize("kind", ["II", "III"])
def test_every_label_keeps_a_node_on_separable_effects(kind):
    # before the data start and the per-epoch count, this probe gave Type-III 67-92 % and
    # Type-II 92-100 %: early winners relabelled nodes and a category lost its node
    for seed in range(3):
        x, y = synthetic_effects(seed)
        best, score, _ = som.best_of_trials(
            kind, x, y, n_labels=8, discrete=(0,), trials=2, epochs=10, seed=seed
        )
        assert score == 1.0
        assert sorted(best.weights[:, -1]) == list(range(8))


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


# --- the feature families' weights ------------------------------------------------------


def test_feature_families_weigh_alike_whatever_their_size():
    from core.features import LAYOUT
    from services.concept.verbs import family, family_weights

    w = family_weights(LAYOUT)
    families = {family(n) for n in LAYOUT}
    assert families == {"azimuth", "zenith", "curv_min", "curv_max", "shape_index", "pos",
                        "theta", "dim", "presence"}  # fmt: skip
    for f in families:  # every family the same squared length
        assert np.sum(w[[family(n) == f for n in LAYOUT]] ** 2) == pytest.approx(1.0)
    assert w[LAYOUT.index("pos_y")] == pytest.approx(1 / np.sqrt(3))
    assert w[LAYOUT.index("zenith_hist_03")] == pytest.approx(1 / 5)


def layout_effects(seed: int = 0, per: int = 40, noise: float = 0.1, signal: float = 0.15):
    """Effect vectors in the perception layout: 7 labels told apart by a few position,
    size and presence slots, every surface slot noise (the harder of the two synthetic
    sets the scaling rule was chosen on)."""
    from core.features import LAYOUT

    rng = np.random.default_rng(seed)
    ix = {n: LAYOUT.index(n) for n in ("pos_x", "pos_y", "pos_z", "dim_z", "theta", "presence")}
    surface = np.array([not n.startswith(("pos_", "dim_", "theta", "presence")) for n in LAYOUT])
    moves = {0: ("pos_y", -signal), 1: ("pos_y", signal), 2: ("pos_x", -signal),
             3: ("pos_x", signal), 4: ("pos_z", 0.4), 5: ("dim_z", -0.4)}  # fmt: skip
    rows, labels = [], []
    for label in range(7):
        for _ in range(per):
            e = rng.normal(0, noise, len(LAYOUT)) * surface
            e[[ix["pos_x"], ix["pos_y"], ix["pos_z"]]] += rng.normal(0, 0.03, 3)
            if label in moves:
                name, by = moves[label]
                e[ix[name]] += by
            if label == 6:  # gone: everything 0, presence -1
                e[:] = 0
                e[ix["presence"]] = -1
            rows.append(np.clip(e, -1, 1))
            labels.append(label)
    return np.array(rows), np.array(labels), ix["presence"]


def test_the_family_rule_makes_unlabelled_maps_find_the_effects_on_synthetic_data():
    """What chose the rule (before any run's accuracy was looked at): without the language
    feature, maps of every kind on weighted effects match the labels better than on the
    unweighted ones, the surfaces' noise no longer drowning the moves."""
    from core.features import LAYOUT
    from services.concept.verbs import family_weights, som_inputs

    effects, truth, presence = layout_effects()
    labels = np.array([str(t) for t in truth])
    scores = {}
    for rule, weights in (("none", None), ("families", family_weights(LAYOUT))):
        x = som_inputs(effects, labels, presence, language=False, weights=weights)
        for kind in ("I", "II", "III"):
            _, scores[rule, kind], _ = som.best_of_trials(
                kind, x, truth, n_labels=7, discrete=(presence,), language=False, trials=2,
                epochs=8, seed=0,
            )  # fmt: skip
    for kind in ("I", "II", "III"):
        assert scores["families", kind] > scores["none", kind], scores
