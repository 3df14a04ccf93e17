"""One interaction of the experiment (thesis 3.2) and its export to CSV and Parquet.

Bus-free: the affordance service's store keeps these, the bus carries them
(``bus_schema.affordance.InteractionRecord``), and the concept service, the report and
``afford export`` read them.
"""

from __future__ import annotations

import csv
import dataclasses
import json
from collections.abc import Iterable
from pathlib import Path

import numpy as np


@dataclasses.dataclass(frozen=True)
class Interaction:
    """One interaction of the experiment (thesis 3.2): the entity's features before and
    after a behavior, the tutor's label, ground truth, and the pose time series."""

    run: str
    object: str
    placement: int
    behavior: str
    seed: int
    label: str
    before: np.ndarray
    after: np.ndarray
    truth: dict
    samples: np.ndarray

    @property
    def key(self) -> tuple[str, str, int, str, int]:
        return (self.run, self.object, self.placement, self.behavior, self.seed)

    @property
    def effect(self) -> np.ndarray:
        """f = o' - o (thesis 3.2): after minus before, per feature."""
        return self.after - self.before


def write_csv(names: list[str], items: Iterable[Interaction], path: str | Path) -> int:
    """One row per interaction: keys, label, features before/after/effect by name."""
    header = ["run", "object", "placement", "behavior", "seed", "effect_label"]
    header += [f"before.{n}" for n in names] + [f"after.{n}" for n in names]
    header += [f"effect.{n}" for n in names]
    n = 0
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        for item in items:
            writer.writerow([*item.key, item.label, *item.before, *item.after, *item.effect])
            n += 1
    return n


def write_parquet(
    run: str, names: list[str], items: Iterable[Interaction], path: str | Path
) -> int:
    """The run as one Parquet table, a row per interaction, in the shape of the public
    affordance data sets: ``object``, ``action``, ``effect`` first, then the keys, the
    noun and adjectives, the features before/after/effect by name, the ground-truth
    poses and the pose time series during the behavior (``samples``: rows of
    t, x, y, z, qx, qy, qz, qw, flattened; what adverbs will be learned from).
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    items = list(items)
    columns: dict[str, list] = {
        "object": [i.object for i in items],
        "action": [i.behavior for i in items],
        "effect": [i.label for i in items],
        "run": [i.run for i in items],
        "placement": [i.placement for i in items],
        "seed": [i.seed for i in items],
        "noun": [i.truth.get("noun", "") for i in items],
        "adjectives": [json.dumps(i.truth.get("adjectives", {})) for i in items],
    }
    for prefix, vectors in (
        ("before", [i.before for i in items]),
        ("after", [i.after for i in items]),
        ("effect", [i.effect for i in items]),
    ):
        matrix = np.array(vectors).reshape(len(items), len(names))
        for k, name in enumerate(names):
            columns[f"{prefix}.{name}"] = matrix[:, k]
    for when in ("before", "after"):
        for field in ("pos", "orn"):
            columns[f"truth.{when}.{field}"] = [i.truth.get(when, {}).get(field) for i in items]
    columns["samples"] = [i.samples.ravel().tolist() for i in items]
    table = pa.table(columns)
    table = table.replace_schema_metadata({"layout": json.dumps(names), "run": run})
    pq.write_table(table, path)
    return len(items)
