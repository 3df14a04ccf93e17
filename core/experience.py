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

import msgspec
import numpy as np


class TruePose(msgspec.Struct, frozen=True, kw_only=True):
    """A pose as only the simulator knows it: pos (m), orn (quaternion x, y, z, w)."""

    pos: list[float]
    orn: list[float]


class Truth(msgspec.Struct, frozen=True, kw_only=True):
    """What only the simulator knows of an interaction, kept beside it for analysis and
    the report and never a learner's input: the object's noun and adjectives (the tutor's),
    ``unseen`` (perception did not see the object before acting: its features are zeros
    and no learner takes the interaction), the behavior's outcome (``reached``,
    ``touched``, the plan's ``reason`` when it did not reach), the true poses before and
    after, for a tool push the ``hand`` that held the ``tool``, and the physics ``engine``
    that carried it out (``bus_schema.sim.ENGINES``; empty in a run from before engines)."""

    noun: str = ""
    adjectives: dict[str, str] = {}
    unseen: bool = False
    reached: bool = False
    touched: bool = False
    reason: str = ""
    before: TruePose | None = None
    after: TruePose | None = None
    hand: str = ""
    tool: str = ""
    engine: str = ""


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
    truth: Truth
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


def table_columns(
    names: list[str], items: Iterable[Interaction], samples: bool = True
) -> dict[str, list | np.ndarray]:
    """A run as columns, a row per interaction, in the shape of the public affordance data
    sets: ``object``, ``action``, ``effect`` first, then the keys, the noun, one
    ``adjective.<pair>`` column per adjective pair (``adjective.edgy-round``: edgy or
    round), the perception flags (``unseen``: not seen before acting, features zero),
    the behavior's outcome (``reached``, ``touched``, ``reason``), the features
    before/after/effect by name, the ground-truth poses and, with ``samples``, the pose time
    series during the behavior (rows of t, x, y, z, qx, qy, qz, qw, flattened). Parquet
    export and ``afford.experiment.data.load_run`` both take these columns."""
    items = list(items)
    truths = [i.truth for i in items]
    pairs = sorted({p for t in truths for p in t.adjectives})
    columns: dict[str, list | np.ndarray] = {
        "object": [i.object for i in items],
        "action": [i.behavior for i in items],
        "effect": [i.label for i in items],
        "run": [i.run for i in items],
        "placement": np.array([i.placement for i in items], dtype=np.int64),
        "seed": np.array([i.seed for i in items], dtype=np.int64),
        "noun": [t.noun for t in truths],
    }
    for pair in pairs:
        columns[f"adjective.{pair}"] = [t.adjectives.get(pair) for t in truths]
    columns["unseen"] = np.array([t.unseen for t in truths], dtype=bool)
    columns["reached"] = np.array([t.reached for t in truths], dtype=bool)
    columns["touched"] = np.array([t.touched for t in truths], dtype=bool)
    columns["reason"] = [t.reason for t in truths]
    for prefix, vectors in (
        ("before", [i.before for i in items]),
        ("after", [i.after for i in items]),
        ("effect", [i.effect for i in items]),
    ):
        matrix = np.array(vectors, dtype=np.float64).reshape(len(items), len(names))
        for k, name in enumerate(names):
            columns[f"{prefix}.{name}"] = matrix[:, k]
    for when in ("before", "after"):
        poses = [getattr(t, when) for t in truths]
        for field in ("pos", "orn"):
            columns[f"truth.{when}.{field}"] = [
                None if pose is None else getattr(pose, field) for pose in poses
            ]
    if samples:
        columns["samples"] = [i.samples.ravel().tolist() for i in items]
    return columns


def write_parquet(
    run: str, names: list[str], items: Iterable[Interaction], path: str | Path
) -> int:
    """The run as one Parquet table with ``table_columns``' columns (pose series included)
    and the run's name and feature layout in the schema's metadata."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    columns = table_columns(names, items, samples=True)
    table = pa.table(columns)
    table = table.replace_schema_metadata({"layout": json.dumps(names), "run": run})
    pq.write_table(table, path)
    return table.num_rows
