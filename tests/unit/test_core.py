"""The shared maths of ``core/`` on small data: ReliefF against its reference, skrebate;
the motion features and the adverb tutor on pose series of known motion."""

from __future__ import annotations

import numpy as np
import pytest
from skrebate import ReliefF

from core import relief


def data(seed=0, n=150):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, 6))
    binary = (x[:, 0] + 0.3 * rng.normal(size=n) > 0).astype(int)
    three = np.digitize(x[:, 1] + 0.2 * rng.normal(size=n), [-0.5, 0.5])
    return x, binary, three


@pytest.mark.parametrize("labels", ["binary", "three"])
@pytest.mark.parametrize("mixed", [False, True])
def test_relieff_gives_skrebates_weights(labels, mixed):
    x, binary, three = data()
    y = binary if labels == "binary" else three
    if mixed:  # a categorical column (3 values): skrebate's mixed-data rules apply
        x[:, 2] = np.random.default_rng(1).integers(0, 3, len(x))
    reference = ReliefF(n_neighbors=10).fit(x, y).feature_importances_
    assert relief.relieff(x, y, 10) == pytest.approx(reference, abs=1e-12)


def test_ranking_puts_the_deciding_features_first_and_skips_constants():
    x, _, three = data()
    x[:, 4] = 1.0  # constant: never ranked
    ranked = relief.ranking(x, three)
    assert ranked[0] == 1  # the feature the labels were made from
    assert 4 not in ranked
    assert list(relief.selection(x, three)) == sorted(ranked)


def test_relieff_refuses_what_it_cannot_weigh():
    x, binary, _ = data()
    with pytest.raises(ValueError, match="same class"):
        relief.relieff(x, np.zeros(len(x)))
    x[0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        relief.relieff(x, binary)


def _series(xs, ys, angles, axis=(1.0, 0.0, 0.0), hz=30.0):
    """A pose series (t, x, y, z, quaternion) turning by ``angles`` about ``axis``."""
    from scipy.spatial.transform import Rotation

    q = Rotation.from_rotvec(np.outer(angles, axis)).as_quat()  # x, y, z, w as pybullet
    t = np.arange(len(xs)) / hz
    return np.column_stack([t, xs, ys, np.zeros(len(xs)), q])


def test_motion_features_and_the_adverb_tutor():
    from core import motion

    r = 0.04  # a ball's radius, m
    d = np.concatenate([np.zeros(5), np.linspace(0, 0.18, 37), np.full(10, 0.18)])
    rolled = motion.motion(_series(np.zeros_like(d), -d, d / r))  # left, rolling: turn = d/r
    assert rolled.displacement == pytest.approx(0.18) and rolled.path == pytest.approx(0.18)
    assert rolled.turn == pytest.approx(0.18 / r, rel=1e-6)
    assert rolled.peak_speed == pytest.approx(0.15, rel=0.01) and rolled.bursts == 1
    assert rolled.duration == pytest.approx(36 / 30)
    assert motion.adverbs(rolled, r) == {
        "near-far": "far", "sliding-rolling": "rolling", "smoothly-jerkily": "smoothly"
    }  # fmt: skip
    spun = motion.motion(_series(-d * 0.5, np.zeros_like(d), d * 10, axis=(0.0, 0.0, 1.0)))
    assert spun.turn == pytest.approx(0.0, abs=1e-9)  # a spin about the vertical is no turn
    assert motion.adverbs(spun, r) == {
        "near-far": "near", "sliding-rolling": "sliding", "smoothly-jerkily": "smoothly"
    }  # fmt: skip
    # stop and go: 0.2 s at rest between two strokes is two bursts; one still sample is not
    stroke = np.linspace(0, 0.06, 13)[1:]
    two = np.concatenate([[0.0], stroke, np.full(6, 0.06), 0.06 + stroke])
    assert motion.motion(_series(two, np.zeros_like(two), np.zeros_like(two))).bursts == 2
    one = np.concatenate([[0.0], stroke, [0.06], 0.06 + stroke])
    jerk = motion.motion(_series(one, np.zeros_like(one), np.zeros_like(one)))
    assert jerk.bursts == 1 and motion.adverbs(jerk, r)["smoothly-jerkily"] == "smoothly"
    still = motion.motion(np.zeros((1, 8)))
    assert still.path == 0.0 and still.bursts == 0
    with pytest.raises(ValueError, match="radius"):
        motion.adverbs(rolled, 0.0)
