"""The experience store on real small data: idempotent records, resume, a crash mid-run."""

from __future__ import annotations

import csv
import multiprocessing as mp
import os
import signal

import numpy as np
import pytest

from core.experience import TruePose, Truth
from services.affordance.store import ExperienceStore, Interaction

LAYOUT = ["pos_x", "pos_y", "presence"]


def item(obj: str, placement: int, behavior: str, label: str = "moved-left") -> Interaction:
    rng = np.random.default_rng(placement)
    return Interaction(
        run="r1",
        object=obj,
        placement=placement,
        behavior=behavior,
        seed=7,
        label=label,
        before=rng.normal(size=3),
        after=rng.normal(size=3),
        truth=Truth(
            before=TruePose(pos=[-0.3, 0.1, 0.0], orn=[0.0, 0.0, 0.0, 1.0]),
            after=TruePose(pos=[-0.3, -0.1, 0.0], orn=[0.0, 0.0, 0.0, 1.0]),
            noun=obj.split("-")[0],
        ),
        samples=rng.normal(size=(5, 8)),
    )


def test_records_once_and_round_trips(tmp_path):
    store = ExperienceStore(tmp_path / "exp.sqlite")
    store.start_run("r1", LAYOUT, {"seed": 7})
    first = item("box-cube", 0, "push-left")
    assert store.record(first) is True
    assert store.record(first) is False  # the same key again: no duplicate
    assert store.count("r1") == 1
    back = next(store.interactions("r1"))
    assert back.key == first.key and back.label == "moved-left"
    assert np.array_equal(back.before, first.before) and np.array_equal(back.samples, first.samples)
    assert np.allclose(back.effect, first.after - first.before)
    assert back.truth == first.truth and back.truth.before.pos == [-0.3, 0.1, 0.0]
    store.close()


def test_a_stored_truth_reads_as_a_truth_with_its_missing_fields_defaulted():
    """A truth stored before a field existed (no ``tool``, an ``unseen`` left out) or with
    a key this code does not know reads with the defaults: ``unseen`` False."""
    from services.affordance.store import TRUTH

    old = b'{"noun": "box", "adjectives": {"edgy-round": "edgy"}, "reached": true, "x": 1}'
    truth = TRUTH.decode(old)
    assert truth == Truth(noun="box", adjectives={"edgy-round": "edgy"}, reached=True)
    assert truth.unseen is False and truth.before is None and truth.tool == ""


def test_layout_is_fixed_per_run_and_vectors_must_match_it(tmp_path):
    store = ExperienceStore(tmp_path / "exp.sqlite")
    store.start_run("r1", LAYOUT)
    store.start_run("r1", LAYOUT)  # same layout: fine
    with pytest.raises(ValueError, match="different feature layout"):
        store.start_run("r1", LAYOUT + ["extra"])
    bad = item("ball", 0, "pull")
    with pytest.raises(ValueError, match="has 2 features; the layout has 3"):
        store.record(Interaction(**{**bad.__dict__, "before": np.zeros(2)}))
    with pytest.raises(KeyError):
        store.layout("nope")


def test_export_names_every_column(tmp_path):
    store = ExperienceStore(tmp_path / "exp.sqlite")
    store.start_run("r1", LAYOUT)
    for p in range(3):
        store.record(item("cup", p, "top-grasp", "grasped"))
    assert store.export_csv("r1", tmp_path / "out.csv") == 3
    with open(tmp_path / "out.csv") as handle:
        rows = list(csv.reader(handle))
    assert rows[0][:6] == ["run", "object", "placement", "behavior", "seed", "effect_label"]
    assert "before.pos_x" in rows[0] and "effect.presence" in rows[0]
    assert len(rows) == 4 and rows[1][5] == "grasped"


def test_parquet_export_has_object_action_effect_and_the_time_series(tmp_path):
    import pyarrow.parquet as pq

    store = ExperienceStore(tmp_path / "exp.sqlite")
    store.start_run("r1", LAYOUT)
    items = [item("cup", p, "push-left", "moved-left") for p in range(4)]
    for it in items:
        store.record(it)
    assert store.export_parquet("r1", tmp_path / "out.parquet") == 4
    table = pq.read_table(tmp_path / "out.parquet")
    assert table.column_names[:3] == ["object", "action", "effect"]
    assert table.num_rows == 4
    rows = table.to_pylist()
    assert rows[2]["effect"] == "moved-left" and rows[2]["noun"] == "cup"
    assert rows[2]["effect.pos_x"] == items[2].effect[0]
    assert rows[2]["truth.after.pos"] == [-0.3, -0.1, 0.0]
    assert np.array_equal(np.reshape(rows[2]["samples"], (-1, 8)), items[2].samples)
    assert table.schema.metadata[b"run"] == b"r1"


def _writer(path: str, ready) -> None:
    store = ExperienceStore(path)
    store.start_run("r1", LAYOUT)
    for p in range(100_000):
        store.record(item("box", p, "pull"))
        if p == 20:
            ready.set()


def test_kill_9_while_writing_loses_at_most_the_row_in_flight(tmp_path):
    path = str(tmp_path / "exp.sqlite")
    ctx = mp.get_context("spawn")
    ready = ctx.Event()
    proc = ctx.Process(target=_writer, args=(path, ready))
    proc.start()
    assert ready.wait(60)
    os.kill(proc.pid, signal.SIGKILL)
    proc.join(10)
    store = ExperienceStore(path)
    keys = store.done("r1")
    placements = sorted(k[2] for k in keys)
    assert placements == list(range(len(placements)))  # a prefix, no hole, no duplicate
    assert len(placements) > 20
    for p in range(len(placements) + 5):  # resuming adds exactly the missing ones
        store.record(item("box", p, "pull"))
    assert store.count("r1") == len(placements) + 5


def test_the_schema_version_is_stamped_and_an_unversioned_store_is_migrated(tmp_path):
    import sqlite3

    from services.affordance.store import SCHEMA_VERSION

    path = tmp_path / "exp.sqlite"
    store = ExperienceStore(path)
    store.start_run("r1", LAYOUT)
    store.record(item("box-cube", 0, "push-left"))
    store.close()
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    db.execute("PRAGMA user_version = 0")  # as a store written before versioning
    db.commit()
    db.close()
    store = ExperienceStore(path)  # stamped again, nothing lost
    assert store.count("r1") == 1
    store.close()
    assert sqlite3.connect(path).execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION


@pytest.mark.parametrize("kind", ["newer", "foreign", "not_sqlite"])
def test_a_store_it_cannot_read_is_refused_by_name(tmp_path, kind):
    import sqlite3

    from services.affordance.store import StoreError

    path = tmp_path / "exp.sqlite"
    if kind == "not_sqlite":
        path.write_bytes(b"this is a text file, not a database\n" * 200)
    else:
        db = sqlite3.connect(path)
        if kind == "newer":
            db.execute("CREATE TABLE runs (run TEXT)")
            db.execute("PRAGMA user_version = 99")
        else:
            db.execute("CREATE TABLE songs (title TEXT)")
        db.commit()
        db.close()
    before = path.read_bytes()
    with pytest.raises(StoreError) as info:
        ExperienceStore(path)
    assert str(path) in str(info.value)
    assert {"newer": "schema 99", "foreign": "songs", "not_sqlite": "not an experience store"}[
        kind
    ] in str(info.value)
    assert path.read_bytes() == before  # refused, not rewritten


def test_a_full_store_refuses_the_write_and_keeps_every_row_before_it(tmp_path):
    from services.affordance.store import StoreFull

    path = tmp_path / "exp.sqlite"
    store = ExperienceStore(path, max_mb=0.06)  # about 15 pages of 4 kB
    store.start_run("r1", LAYOUT)
    stored = 0
    with pytest.raises(StoreFull, match="is full") as info:
        for placement in range(10_000):
            big = item("box-cube", placement, "push-left")
            big = Interaction(**{**big.__dict__, "samples": np.zeros((60, 8))})  # ~4 kB
            store.record(big)
            stored += 1
    assert "resume" in str(info.value) and 3 < stored < 100
    assert store.count("r1") == stored  # the refused one rolled back whole
    store.close()
    store = ExperienceStore(path)  # no cap: it resumes
    assert store.count("r1") == stored
    assert len(list(store.interactions("r1"))) == stored  # every row reads back
    assert store.record(item("box-cube", 99_999, "pull"))
    store.close()
