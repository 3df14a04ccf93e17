"""Robust Growing Neural Gas with the MDL criterion (Qin & Suganthan 2004), thesis A.3.

The thesis clusters the (mean, variance) points of features (Algorithm 1) with RGNG and
reads 3 or 4 clusters off the result. This is our reading of the algorithm, small enough
to check by hand:

- growing neural gas (Fritzke 1995): start with two nodes; for each input move the
  nearest node by ``eps_b`` and its topological neighbours by ``eps_n`` towards it, age
  the winner's edges, connect the two nearest nodes, drop edges older than ``max_age``;
  after each size's passes insert a node at the point farthest from every node (see the
  comment there for why not Fritzke's halfway point).
- robustness: an input far from its winner compared with the running mean distance
  moves the nodes less (the step is scaled by min(1, mean / distance)), so outliers do
  not drag prototypes; each size ends with a few robust Lloyd steps (medians).
- MDL: at every size k the description length of the data under the prototypes is
  L(k) = k sum_d log2(1 + R_d / eta)                  (the prototypes, to precision eta)
       + sum_c n_c log2(N / n_c)                      (each point's prototype index,
                                                       entropy coded: n_c points in c)
       + sum_c n_c sum_d log2(1 + s_cd / eta)         (the residuals, coded at the
                                                       spread s_cd of cluster c about
                                                       its centre in dimension d)
  on standardised data (R_d: the range of dimension d; eta: ``precision``). A cluster
  that swallows distant points becomes wide and every one of its points costs more, so
  separate groups pay for their own prototype. The size with the smallest L is returned.
"""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass
class RGNGResult:
    centres: np.ndarray  # k x d, in the input's units
    labels: np.ndarray  # N: each point's nearest centre
    k: int
    mdl: dict[int, float]  # description length (bits) per size tried


def description_length(z: np.ndarray, centres: np.ndarray, precision: float) -> float:
    """L(k) of standardised points ``z`` under ``centres`` (see the module docstring)."""
    n, d = z.shape
    k = len(centres)
    span = np.maximum(z.max(axis=0) - z.min(axis=0), precision)
    model = k * float(np.sum(np.log2(span / precision + 1.0)))
    nearest = np.argmin(((z[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2), axis=1)
    data = 0.0
    for c in range(k):
        mine = z[nearest == c]
        if not len(mine):
            continue
        spread = np.sqrt(np.mean((mine - centres[c]) ** 2, axis=0))  # about the centre
        data += len(mine) * np.log2(n / len(mine))  # the indices, entropy coded
        data += len(mine) * float(np.sum(np.log2(1.0 + spread / precision)))  # residuals
    return model + data


def _robust_lloyd(z: np.ndarray, centres: np.ndarray, steps: int = 5) -> np.ndarray:
    centres = centres.copy()
    for _ in range(steps):
        nearest = np.argmin(((z[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2), axis=1)
        for c in range(len(centres)):
            mine = z[nearest == c]
            if len(mine):
                centres[c] = np.median(mine, axis=0)
    return centres


def rgng(
    points: np.ndarray,
    *,
    max_nodes: int = 8,
    min_nodes: int = 2,
    passes: int = 4,
    min_steps: int = 2000,
    eps_b: float = 0.05,
    eps_n: float = 0.006,
    max_age: int = 50,
    precision: float = 0.1,
    seed: int = 0,
) -> RGNGResult:
    """Cluster ``points`` (N x d); the node count between ``min_nodes`` and ``max_nodes``
    is chosen by MDL. Seeded: the same seed gives the same result."""
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or len(points) < 2:
        raise ValueError(f"rgng needs an N x d array with N >= 2, got shape {points.shape}")
    rng = np.random.default_rng(seed)
    mean, scale = points.mean(axis=0), points.std(axis=0)
    scale[scale == 0] = 1.0
    z = (points - mean) / scale
    nodes = [z[i].copy() for i in rng.choice(len(z), 2, replace=False)]
    errors = [0.0, 0.0]
    edges: dict[tuple[int, int], int] = {(0, 1): 0}
    mean_distance = 1.0
    sizes: dict[int, np.ndarray] = {}
    max_nodes = min(max_nodes, len(np.unique(z, axis=0)))
    while True:
        steps = max(passes * len(z), min_steps)  # small data sets: sampled repeatedly
        order = np.concatenate([rng.permutation(len(z)) for _ in range(-(-steps // len(z)))])
        for i in order[:steps]:
            x = z[i]
            w = np.array(nodes)
            dist = np.linalg.norm(w - x, axis=1)
            s1, s2 = (int(j) for j in np.argsort(dist)[:2])
            mean_distance = 0.99 * mean_distance + 0.01 * dist[s1]
            rate = min(1.0, mean_distance / max(dist[s1], 1e-12))  # outliers move less
            errors[s1] += dist[s1] ** 2
            nodes[s1] += eps_b * rate * (x - nodes[s1])
            for a, b in list(edges):
                if s1 in (a, b):
                    other = b if a == s1 else a
                    nodes[other] += eps_n * rate * (x - nodes[other])
                    edges[(a, b)] += 1
            edges[tuple(sorted((s1, s2)))] = 0
            edges = {e: age for e, age in edges.items() if age <= max_age}
        centres = _robust_lloyd(z, np.array(nodes))
        nodes = [c.copy() for c in centres]
        if len(nodes) >= min(min_nodes, max_nodes):  # too few distinct points: what there is
            sizes[len(nodes)] = centres
        if len(nodes) >= max_nodes:
            break
        # Insert where the data are explained worst: Fritzke inserts between the two nodes
        # of largest accumulated error; on the few, repeated (mean, variance) points of
        # Algorithm 1 that left nodes stranded between clusters, so the new node starts at
        # the point farthest from every node and the adaptation above moves it from there.
        w = np.array(nodes)
        far = np.min(np.linalg.norm(z[:, None, :] - w[None, :, :], axis=2), axis=1)
        start_at = z[int(np.argmax(far))].copy()
        nearest = int(np.argmin(np.linalg.norm(w - start_at, axis=1)))
        nodes.append(start_at)
        edges[(nearest, len(nodes) - 1)] = 0
        errors = [0.0] * len(nodes)
    mdl = {k: description_length(z, c, precision) for k, c in sizes.items()}
    k = min(mdl, key=mdl.get)
    centres = sizes[k]
    labels = np.argmin(((z[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2), axis=1)
    return RGNGResult(centres=centres * scale + mean, labels=labels, k=k, mdl=mdl)
