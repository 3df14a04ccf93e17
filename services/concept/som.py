"""The modified self-organizing map of thesis 3.4.1 (Algorithm 4) for verb categories.

Input: an effect vector (continuous features, scaled to [0, 1] by the caller) plus, for
Types I-III, the language feature: the tutor's effect label as an integer. Discrete
features (the language and the presence change) use the discrete distance of Eq. 3.7:
0 when equal, 1 otherwise.

- priming: there are as many nodes as effect labels, on a ``rows x cols`` grid, and every
  node starts with a unique language value (a random permutation); its other weights start
  at an input of that label (``SOM.initialise``: the thesis says nothing of them).
- activation of node i (the winner has the smallest):
  Type-I   A = sum_j |v_j - w_ij|              (Eq. 3.1 read as the city-block distance,
                                                METHOD.md's ruling: the printed signed sum
                                                is smallest for the node of the largest
                                                weights whatever the input; ``I-sum``, the
                                                printed sum's magnitude |sum_j (v_j - w_ij)|,
                                                is kept as an ablation)
  Type-II  A = sum_j (v_j - w_ij)^2             (Eq. 3.3)
  Type-III A = (sum_j |v_j - w_ij|^f)^(1/f)     (Eq. 3.5, f = the number of features)
  with the discrete distance standing for (v_j - w_ij) on discrete features.
- final activation (neighbourhood) of node i at grid distance beta_i from the winner:
  Type-I y = exp(-beta_i / (2 sqrt(n))) (Eq. 3.2, n nodes); Types II, III
  y = exp(-beta_i^2 / s_n^2) (Eq. 3.4), s_n shrinking linearly over the epochs.
- update: dw_ij = alpha (v_j - w_ij) y_i with alpha = 0.1 (Eq. 3.6) on continuous weights;
  a discrete weight of node i becomes the value it has won most often (Eq. 3.8), counted
  over each epoch's wins (``SOM.fit`` says why).
- Type-0: the same maps without the language feature; the best of the three is kept.

A map's category for an input is the language weight of its winner. ``accuracy`` compares
that with the ground truth, with the language feature presented (as the thesis measures
Types I-III) or withheld (how a new, unlabelled effect is categorised).
"""

from __future__ import annotations

import dataclasses

import numpy as np

KINDS = ("I", "II", "III")
ABLATIONS = ("I-sum",)  # Type-I as printed (its magnitude), beside the ruled reading


@dataclasses.dataclass
class SOM:
    """One modified SOM. ``discrete``: indices of discrete features among the inputs;
    ``language``: whether the last input column is the language feature (also discrete)."""

    kind: str
    n_labels: int
    n_features: int
    discrete: tuple[int, ...] = ()
    language: bool = True
    rows: int = 2
    alpha: float = 0.1
    seed: int = 0
    weights: np.ndarray = dataclasses.field(init=False)
    counts: list = dataclasses.field(init=False)

    def __post_init__(self) -> None:
        if self.kind not in KINDS + ABLATIONS:
            raise ValueError(f"SOM kind must be one of {KINDS + ABLATIONS}, got {self.kind!r}")
        rng = np.random.default_rng(self.seed)
        n = self.n_labels
        self.cols = int(np.ceil(n / self.rows))
        width = self.n_features + (1 if self.language else 0)
        self.weights = rng.uniform(0.0, 1.0, (n, width))
        self._discrete = list(self.discrete) + ([self.n_features] if self.language else [])
        for j in self.discrete:  # discrete features start at a value they can take
            self.weights[:, j] = np.round(self.weights[:, j])
        if self.language:
            self.weights[:, -1] = rng.permutation(n)  # priming: a unique label per node
        self.counts = [dict() for _ in range(n)]  # per node: {feature: {value: wins}}
        grid = np.array([(i // self.cols, i % self.cols) for i in range(n)], dtype=float)
        self._grid = np.linalg.norm(grid[:, None, :] - grid[None, :, :], axis=2)
        self._continuous = np.array([j for j in range(width) if j not in self._discrete], dtype=int)
        self._discrete_idx = np.array(self._discrete, dtype=int)

    # --- distances --------------------------------------------------------------------

    def _activation(self, dc: np.ndarray, dd: np.ndarray) -> np.ndarray:
        """Activations from the continuous differences ``dc`` (v - w) and the discrete
        distances ``dd`` (0 or 1), both n_nodes x their features."""
        if self.kind == "I":
            return np.abs(dc).sum(axis=1) + dd.sum(axis=1)
        if self.kind == "I-sum":
            return np.abs(dc.sum(axis=1) + dd.sum(axis=1))
        if self.kind == "II":
            return np.einsum("ij,ij->i", dc, dc) + dd.sum(axis=1)
        f = dc.shape[1] + dd.shape[1]  # Type-III: Minkowski of order f, computed stably
        a = np.abs(dc)
        top = np.maximum(a.max(axis=1, initial=0.0), dd.max(axis=1, initial=0.0))
        top[top == 0] = 1.0
        total = ((a / top[:, None]) ** f).sum(axis=1) + ((dd / top[:, None]) ** f).sum(axis=1)
        return top * total ** (1.0 / f)

    def activation(self, v: np.ndarray, use_language: bool = True) -> np.ndarray:
        disc = self._discrete_idx
        if self.language and not use_language:
            disc = disc[disc != self.n_features]
        dc = v[self._continuous][None, :] - self.weights[:, self._continuous]
        dd = (self.weights[:, disc] != v[disc]).astype(float)
        return self._activation(dc, dd)

    def winner(self, v: np.ndarray, use_language: bool = True) -> int:
        return int(np.argmin(self.activation(v, use_language)))

    def neighbourhood(self, winner: int, s_n: float) -> np.ndarray:
        beta = self._grid[winner]
        if self.kind in ("I", "I-sum"):
            return np.exp(-beta / (2.0 * np.sqrt(len(beta))))
        return np.exp(-(beta**2) / max(s_n, 1e-6) ** 2)

    # --- learning ---------------------------------------------------------------------

    def initialise(self, inputs: np.ndarray) -> SOM:
        """Start every node at an input (thesis 3.4.1 primes the language weight only; the
        other weights start here at the data rather than uniform in [0, 1], which for
        effects centred on 0.5 put every node far from every input, so the first winners
        were chosen by the language term alone and dragged across the map). A node primed
        with a label starts at an input of that label when the data has one, else at any
        input; the presence weight is that input's (mostly 0: nothing appeared or
        vanished), no longer a random 0 or 1 that only half the nodes could ever match."""
        rng = np.random.default_rng(self.seed + 2)
        for i in range(self.n_labels):
            pool = np.arange(len(inputs))
            if self.language:
                mine = np.flatnonzero(inputs[:, -1] == self.weights[i, -1])
                pool = mine if mine.size else pool
            row = inputs[rng.choice(pool)]
            keep = self.weights[i, -1] if self.language else None
            self.weights[i] = row
            if self.language:
                self.weights[i, -1] = keep
        return self

    def fit(self, inputs: np.ndarray, epochs: int = 20, init: bool = True) -> SOM:
        """Train on ``inputs`` (N x width, language last when ``language``); ``init``
        starts the nodes at the data first (see ``initialise``).

        Eq. 3.8 (a discrete weight is the value its node has won most often) is applied
        at the end of each epoch over that epoch's wins: counted from the first input, the
        winners chosen while the map was still unordered outvoted the settled map for
        good and could leave a label with no node; counted per epoch, the last epoch (the
        smallest neighbourhood) decides. A node that won nothing keeps its value."""
        fit_together([self], inputs, epochs, init)
        return self

    def _batch_activation(self, dc: np.ndarray, dd: np.ndarray) -> np.ndarray:
        """``_activation`` of several maps at once: maps x nodes x features in, maps x
        nodes out, each map's numbers as ``_activation`` gives them."""
        if self.kind == "I":
            return np.abs(dc).sum(axis=-1) + dd.sum(axis=-1)
        if self.kind == "I-sum":
            return np.abs(dc.sum(axis=-1) + dd.sum(axis=-1))
        if self.kind == "II":
            return np.einsum("tij,tij->ti", dc, dc) + dd.sum(axis=-1)
        f = dc.shape[-1] + dd.shape[-1]
        a = np.abs(dc)
        top = np.maximum(a.max(axis=-1, initial=0.0), dd.max(axis=-1, initial=0.0))
        top[top == 0] = 1.0
        total = ((a / top[..., None]) ** f).sum(axis=-1) + ((dd / top[..., None]) ** f).sum(axis=-1)
        return top * total ** (1.0 / f)

    def categories(self, inputs: np.ndarray, use_language: bool = True) -> np.ndarray:
        """The category (label index) of each input: its winner's language weight; without
        a language feature, the winning node's index."""
        wins = np.array([self.winner(v, use_language) for v in inputs])
        if not self.language:
            return wins
        return self.weights[wins, -1].astype(int)


def fit_together(maps: list[SOM], inputs: np.ndarray, epochs: int, init: bool = True) -> None:
    """Train maps of one kind and shape side by side on ``inputs`` (``SOM.fit`` for each):
    each map keeps its own seeded order of the inputs; the maps' k-th inputs are taken in
    one step, so a best-of-trials run costs one pass of Python, not one per trial. Each
    map ends with the numbers it gets trained alone (tests/unit/test_concept.py)."""
    first = maps[0]
    if init:
        for m in maps:
            m.initialise(inputs)
    rngs = [np.random.default_rng(m.seed + 1) for m in maps]
    start = max(first.rows, first.cols) / 2.0
    cont, disc = first._continuous, first._discrete_idx
    order = np.concatenate([cont, disc])
    weights = np.stack([m.weights[:, order] for m in maps])  # maps x nodes x width
    data = np.ascontiguousarray(inputs[:, order], dtype=float)
    nc = len(cont)
    wc, wd = weights[:, :, :nc], weights[:, :, nc:]
    xc, xd = data[:, :nc], data[:, nc:]
    wins = np.empty((len(maps), len(inputs)), dtype=int)
    ids = np.arange(len(maps))
    for epoch in range(epochs):
        s_n = start + (0.5 - start) * epoch / max(1, epochs - 1)
        rate = first.alpha * np.array([first.neighbourhood(i, s_n) for i in range(first.n_labels)])
        perms = np.stack([rng.permutation(len(inputs)) for rng in rngs], axis=1)  # N x maps
        for ks in perms:
            dc = xc[ks][:, None, :] - wc
            won = np.argmin(first._batch_activation(dc, (wd != xd[ks][:, None, :]).astype(float)),
                            axis=1)  # fmt: skip
            wins[ids, ks] = won
            wc += rate[won][:, :, None] * dc  # Eq. 3.6: dw = alpha (v - w) y
        for t, m in enumerate(maps):  # Eq. 3.8 over the epoch just ended
            for node in range(m.n_labels):
                mine = xd[wins[t] == node]
                if not len(mine):
                    continue
                m.counts[node] = {}
                for col, j in enumerate(disc):
                    values, votes = np.unique(mine[:, col], return_counts=True)
                    wd[t, node, col] = values[np.argmax(votes)]
                    m.counts[node][int(j)] = dict(zip(values.tolist(), votes.tolist(), strict=True))
    for t, m in enumerate(maps):
        m.weights[:, order] = weights[t]


def node_labels(som: SOM, inputs: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """For a map without language: each node's majority ground-truth label (-1 if it won
    nothing), so its clusters can be compared with the labels."""
    wins = som.categories(inputs)
    out = np.full(som.n_labels, -1)
    for node in range(som.n_labels):
        mine = truth[wins == node]
        if mine.size:
            out[node] = np.bincount(mine).argmax()
    return out


def accuracy(som: SOM, inputs: np.ndarray, truth: np.ndarray, use_language: bool = True) -> float:
    """Share of inputs whose category equals the ground truth (language maps), or whose
    node's majority label does (Type-0)."""
    if som.language:
        return float(np.mean(som.categories(inputs, use_language) == truth))
    labels = node_labels(som, inputs, truth)
    return float(np.mean(labels[som.categories(inputs)] == truth))


def best_of_trials(
    kind: str,
    inputs: np.ndarray,
    truth: np.ndarray,
    *,
    n_labels: int,
    discrete: tuple[int, ...] = (),
    language: bool = True,
    trials: int = 5,
    epochs: int = 20,
    seed: int = 0,
) -> tuple[SOM, float, list[float]]:
    """Train ``trials`` seeded maps; keep the one best matching the ground truth (thesis
    3.4.1). ``inputs`` carry the language column last when ``language``. Returns the map,
    its accuracy and every trial's accuracy."""
    scores, best, best_score = [], None, -1.0
    maps = [
        SOM(kind, n_labels=n_labels, n_features=inputs.shape[1] - (1 if language else 0),
            discrete=discrete, language=language, seed=seed * 1000 + t)
        for t in range(trials)
    ]  # fmt: skip
    fit_together(maps, inputs, epochs)
    for som in maps:
        score = accuracy(som, inputs, truth)
        scores.append(score)
        if score > best_score:
            best, best_score = som, score
    return best, best_score, scores
