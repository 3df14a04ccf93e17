"""The shared maths of ``core/`` on small data: ReliefF against its reference, skrebate."""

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
