"""The experience store: every interaction (entity, behavior, effect) in one SQLite file.

One row per interaction, keyed by (run, object, placement, behavior, seed): recording the
same key again changes nothing, so a re-run never duplicates and an interrupted run resumes
by skipping the keys it already has. Each interaction is written in its own transaction
(WAL journal): a crash loses at most the interaction in flight. Feature vectors and the
pose time series are stored as little-endian float64 blobs; the feature layout (slot names)
is stored once per run, so an export names every column.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import sqlite3
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np


def default_path(data_dir: str | Path) -> Path:
    """Where the store lives in a data folder (the experiment writes it, affordance reads it)."""
    return Path(data_dir) / "experience.sqlite"


SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    run TEXT PRIMARY KEY,
    layout TEXT NOT NULL,          -- JSON list of feature slot names
    created REAL NOT NULL,
    config TEXT NOT NULL DEFAULT '{}'
);
CREATE TABLE IF NOT EXISTS interactions (
    run TEXT NOT NULL REFERENCES runs(run),
    object TEXT NOT NULL,
    placement INTEGER NOT NULL,
    behavior TEXT NOT NULL,
    seed INTEGER NOT NULL,
    label TEXT NOT NULL,           -- the tutor's effect label
    before BLOB NOT NULL,          -- features before (float64, layout order)
    after BLOB NOT NULL,           -- features after
    truth TEXT NOT NULL,           -- JSON: ground-truth poses before/after, flags
    samples BLOB NOT NULL,         -- N x 8 float64: t, x, y, z, qx, qy, qz, qw
    recorded REAL NOT NULL,
    PRIMARY KEY (run, object, placement, behavior, seed)
);
"""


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


def _blob(array: np.ndarray) -> bytes:
    return np.ascontiguousarray(array, dtype="<f8").tobytes()


class ExperienceStore:
    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.db = sqlite3.connect(self.path, timeout=30.0, check_same_thread=False)
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("PRAGMA synchronous=NORMAL")
        self.db.executescript(SCHEMA)

    def close(self) -> None:
        self.db.close()

    def start_run(self, run: str, layout: list[str], config: dict | None = None) -> None:
        """Declare a run and its feature layout; a second call must give the same layout."""
        row = self.db.execute("SELECT layout FROM runs WHERE run = ?", (run,)).fetchone()
        if row is not None:
            if json.loads(row[0]) != list(layout):
                raise ValueError(f"run {run!r} exists with a different feature layout")
            return
        with self.db:
            self.db.execute(
                "INSERT INTO runs (run, layout, created, config) VALUES (?, ?, ?, ?)",
                (run, json.dumps(list(layout)), time.time(), json.dumps(config or {})),
            )

    def layout(self, run: str) -> list[str]:
        row = self.db.execute("SELECT layout FROM runs WHERE run = ?", (run,)).fetchone()
        if row is None:
            raise KeyError(f"no run {run!r}; runs: {self.runs()}")
        return json.loads(row[0])

    def runs(self) -> list[str]:
        return [r[0] for r in self.db.execute("SELECT run FROM runs ORDER BY created")]

    def record(self, item: Interaction) -> bool:
        """Store one interaction in its own transaction; False if its key was already there."""
        size = len(self.layout(item.run))
        for name, vector in (("before", item.before), ("after", item.after)):
            if len(vector) != size:
                raise ValueError(f"`{name}` has {len(vector)} features; the layout has {size}")
        with self.db:
            cursor = self.db.execute(
                "INSERT OR IGNORE INTO interactions VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    *item.key,
                    item.label,
                    _blob(item.before),
                    _blob(item.after),
                    json.dumps(item.truth),
                    _blob(item.samples),
                    time.time(),
                ),
            )
        return cursor.rowcount == 1

    def done(self, run: str) -> set[tuple[str, str, int, str, int]]:
        """Keys already stored for ``run`` (what a resumed run skips)."""
        rows = self.db.execute(
            "SELECT run, object, placement, behavior, seed FROM interactions WHERE run = ?", (run,)
        )
        return {tuple(r) for r in rows}

    def count(self, run: str | None = None) -> int:
        if run is None:
            return self.db.execute("SELECT COUNT(*) FROM interactions").fetchone()[0]
        return self.db.execute(
            "SELECT COUNT(*) FROM interactions WHERE run = ?", (run,)
        ).fetchone()[0]

    def interactions(self, run: str) -> Iterator[Interaction]:
        rows = self.db.execute(
            "SELECT run, object, placement, behavior, seed, label, before, after, truth, samples"
            " FROM interactions WHERE run = ? ORDER BY object, placement, behavior, seed",
            (run,),
        )
        for r in rows:
            samples = np.frombuffer(r[9], "<f8")
            yield Interaction(
                run=r[0],
                object=r[1],
                placement=r[2],
                behavior=r[3],
                seed=r[4],
                label=r[5],
                before=np.frombuffer(r[6], "<f8"),
                after=np.frombuffer(r[7], "<f8"),
                truth=json.loads(r[8]),
                samples=samples.reshape(-1, 8),
            )

    def export_csv(self, run: str, path: str | Path) -> int:
        """One row per interaction: keys, label, features before/after/effect by name."""
        names = self.layout(run)
        header = ["run", "object", "placement", "behavior", "seed", "effect_label"]
        header += [f"before.{n}" for n in names] + [f"after.{n}" for n in names]
        header += [f"effect.{n}" for n in names]
        n = 0
        with open(path, "w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(header)
            for item in self.interactions(run):
                writer.writerow([*item.key, item.label, *item.before, *item.after, *item.effect])
                n += 1
        return n

    def export_parquet(self, run: str, path: str | Path) -> int:
        """The run as one Parquet table, a row per interaction, in the shape of the public
        affordance data sets: ``object``, ``action``, ``effect`` first, then the keys, the
        noun and adjectives, the features before/after/effect by name, the ground-truth
        poses and the pose time series during the behavior (``samples``: rows of
        t, x, y, z, qx, qy, qz, qw, flattened; what adverbs will be learned from).
        """
        import pyarrow as pa
        import pyarrow.parquet as pq

        names = self.layout(run)
        items = list(self.interactions(run))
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
