"""The cost of categorising an effect by each distance as the data grow (thesis 4.6).

Prototype distances (d_mm, d_pm) compare an instance with one mean and variance per
category: O(N |E|) for N features and |E| categories, whatever the number of stored
instances. The exemplar distance (d_e) compares it with every stored instance:
O(N sum_j |E_j|). ``measure`` times both on synthetic categories of growing size (and
growing feature counts) drawn from a model's own prototypes.
"""

from __future__ import annotations

import time

import numpy as np

from core import distances


def measure(
    means: np.ndarray,
    variances: np.ndarray,
    consistent: np.ndarray,
    *,
    members_per_category=(10, 50, 100, 200, 400),
    features=None,
    queries: int = 50,
    repeats: int = 3,
    seed: int = 0,
) -> list[dict]:
    """Seconds per categorisation for each distance, per (members per category, features).

    Members are drawn from each category's Gaussian (its means and variances), so the
    timings depend only on the sizes. Returns rows: members, features, and a mean time
    per distance kind."""
    rng = np.random.default_rng(seed)
    n_cat, n_feat = means.shape
    features = features or (n_feat,)
    rows = []
    for f in features:
        cols = np.arange(min(f, n_feat))
        m, v, c = means[:, cols], variances[:, cols], consistent[:, cols]
        for size in members_per_category:
            members = [rng.normal(m[j], np.sqrt(v[j]), (size, len(cols))) for j in range(n_cat)]
            probes = rng.normal(m[0], np.sqrt(v[0]) + 1e-3, (queries, len(cols)))
            row = {"members": size, "features": len(cols), "categories": n_cat}
            for kind in distances.DISTANCES:
                best = float("inf")
                for _ in range(repeats):  # the least disturbed of a few passes
                    started = time.perf_counter()
                    for q in probes:
                        distances.nearest(q, kind, m, v, c, members)
                    best = min(best, (time.perf_counter() - started) / queries)
                row[kind] = best
            rows.append(row)
    return rows
