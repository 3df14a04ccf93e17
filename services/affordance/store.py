"""The experience store: every interaction (entity, behavior, effect) in one SQLite file.

One row per interaction, keyed by (run, object, placement, behavior, seed): recording the
same key again changes nothing, so a re-run never duplicates and an interrupted run resumes
by skipping the keys it already has. Each interaction is written in its own transaction
(WAL journal): a crash loses at most the interaction in flight. Feature vectors and the
pose time series are stored as little-endian float64 blobs; the feature layout (slot names)
is stored once per run, so an export names every column.
"""

from __future__ import annotations

import json
import sqlite3
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from core.experience import Interaction, write_csv, write_parquet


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

    def interactions(
        self, run: str, offset: int = 0, limit: int = -1, samples: bool = True
    ) -> Iterator[Interaction]:
        """The run's interactions in key order, ``limit`` of them (-1: all) from ``offset``;
        without ``samples`` the pose series is left empty (what most readers want)."""
        series = "samples" if samples else "x''"
        rows = self.db.execute(
            "SELECT run, object, placement, behavior, seed, label, before, after, truth, "
            f"{series} FROM interactions WHERE run = ?"
            " ORDER BY object, placement, behavior, seed LIMIT ? OFFSET ?",
            (run, limit, offset),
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

    def info(self, run: str) -> dict:
        """A run's created time, config and size."""
        row = self.db.execute(
            "SELECT created, config, layout FROM runs WHERE run = ?", (run,)
        ).fetchone()
        if row is None:
            raise KeyError(f"no run {run!r}; runs: {self.runs()}")
        return {
            "run": run,
            "created": row[0],
            "config": json.loads(row[1]),
            "features": len(json.loads(row[2])),
            "count": self.count(run),
        }

    def export_csv(self, run: str, path: str | Path) -> int:
        return write_csv(self.layout(run), self.interactions(run), path)

    def export_parquet(self, run: str, path: str | Path) -> int:
        return write_parquet(run, self.layout(run), self.interactions(run), path)
