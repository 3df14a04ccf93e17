"""The experience store: every interaction (entity, behavior, effect) in one SQLite file.

One row per interaction, keyed by (run, object, placement, behavior, seed): recording the
same key again changes nothing, so a re-run never duplicates and an interrupted run resumes
by skipping the keys it already has. Each interaction is written in its own transaction
(WAL journal): a crash loses at most the interaction in flight. Feature vectors and the
pose time series are stored as little-endian float64 blobs; the feature layout (slot names)
is stored once per run, so an export names every column.

The file carries its schema version (SQLite's ``user_version``): a store from before
versioning (the same tables, version 0) is stamped, one written by a newer version or a file
that is not a store is refused with ``StoreError`` naming it. A write that does not fit (a
full disk, or the optional size cap) raises ``StoreFull`` and stores nothing of that
interaction: every row committed before it stays.
"""

from __future__ import annotations

import json
import sqlite3
import time
from collections.abc import Iterator
from pathlib import Path

import msgspec
import numpy as np

from core.experience import Interaction, Truth, write_csv, write_parquet

TRUTH = msgspec.json.Decoder(Truth)  # a stored interaction's ground truth

#: The schema this code reads and writes (``PRAGMA user_version``).
SCHEMA_VERSION = 1


class StoreError(Exception):
    """The store cannot be used as it is (not a store, a newer schema, a broken file)."""


class StoreFull(StoreError):
    """A write did not fit: the disk (or the size cap) is full; nothing of it was stored."""


def default_path(data_dir: str | Path) -> Path:
    """Where the store lives in a data folder (the affordance service's: the only process
    that opens it)."""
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
    """The store in one SQLite file; ``max_mb`` > 0 caps its size (a shared disk)."""

    def __init__(self, path: str | Path, max_mb: float = 0.0):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.db = sqlite3.connect(self.path, timeout=30.0, check_same_thread=False)
        try:
            self._open(max_mb)
        except sqlite3.DatabaseError as exc:  # not an SQLite file at all, or a broken one
            self.db.close()
            raise StoreError(f"{self.path} is not an experience store: {exc}") from None
        except StoreError:
            self.db.close()
            raise

    def _open(self, max_mb: float) -> None:
        version = self.db.execute("PRAGMA user_version").fetchone()[0]
        tables = {
            r[0] for r in self.db.execute("SELECT name FROM sqlite_master WHERE type='table'")
        }
        if version > SCHEMA_VERSION:
            raise StoreError(
                f"{self.path} has store schema {version}; this afford reads {SCHEMA_VERSION}: "
                "use a newer afford, or another data folder"
            )
        if version == 0 and tables and not {"runs", "interactions"} <= tables:
            raise StoreError(
                f"{self.path} is an SQLite file but not an experience store "
                f"(tables: {sorted(tables)})"
            )
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("PRAGMA synchronous=NORMAL")
        self.db.executescript(SCHEMA)
        if version == 0:  # new, or from before versioning (the same tables): stamp it
            self.db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
        if max_mb > 0:
            page = self.db.execute("PRAGMA page_size").fetchone()[0]
            self.db.execute(f"PRAGMA max_page_count = {max(1, int(max_mb * 2**20 / page))}")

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
        try:
            with self.db:  # one transaction: committed whole, or rolled back whole
                cursor = self.db.execute(
                    "INSERT OR IGNORE INTO interactions VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (
                        *item.key,
                        item.label,
                        _blob(item.before),
                        _blob(item.after),
                        msgspec.json.encode(item.truth).decode(),
                        _blob(item.samples),
                        time.time(),
                    ),
                )
        except sqlite3.OperationalError as exc:
            if "full" in str(exc):  # SQLITE_FULL: the disk, or max_page_count
                raise StoreFull(
                    f"the experience store {self.path} is full ({exc}); this interaction was "
                    "not stored, every one before it was: free space and run the same command "
                    "again to resume"
                ) from None
            raise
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
                truth=TRUTH.decode(r[8]),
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
