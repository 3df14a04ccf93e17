"""``afford collect`` over the real services: a quick preset, kill -9 of the collector and of
a simulator worker in the middle of a run, the progress stream, then training and
evaluation over the bus on what was collected."""

from __future__ import annotations

import json
import os
import signal
import threading
import time

import msgpack
import pytest

from bus_schema.sim import BEHAVIORS
from services.affordance.store import ExperienceStore
from services.common.client import call
from tests.integration.experiment import collect, stored, wait_stored

# each test collects interactions with the real workers first (30-90 s on 2 cores)
pytestmark = pytest.mark.timeout(600)


def test_quick_collect_then_kill_9_and_resume_stores_each_interaction_once(stack):
    env, path, _ = stack
    proc = collect(env, "--run", "r", wait=False)
    wait_stored(path, "r", 2)  # kill it after at least two interactions are stored
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(10)
    store = ExperienceStore(path)
    partial = store.count("r")
    store.close()
    assert 2 <= partial < 6
    out = collect(env, "--run", "r")
    assert f"stored 6 interactions in run r ({partial} were there already" in out
    store = ExperienceStore(path)
    items = list(store.interactions("r"))
    assert len(items) == 6 == len({i.key for i in items})
    assert sorted(i.behavior for i in items) == sorted(
        ["top-grasp", "side-grasp", "push-left", "push-right", "push-forward", "pull"]
    )
    for item in items:
        assert item.before[-1] == 1.0  # seen before acting
        assert item.label in (
            "moved-left",
            "moved-right",
            "moved-forward",
            "pulled",
            "grasped",
            "knocked",
            "disappeared",
            "no-change",
        )
        assert item.samples.shape[1] == 8 and len(item.samples) > 10
    again = collect(env, "--run", "r")  # a third run finds everything stored
    assert "(6 were there already" in again


def test_simulator_killed_mid_run_is_waited_for_and_nothing_is_lost(stack, start_service, bus):
    """kill -9 of the simulator worker while `afford collect` runs; a new simulator comes up
    (as the launcher would restart it); the same collection goes on and completes with
    every planned interaction stored exactly once."""
    env, path, sim = stack
    proc = collect(env, "--run", "k", wait=False)
    wait_stored(path, "k", 2)
    os.kill(sim.popen.pid, signal.SIGKILL)
    sim.popen.wait(10)
    deadline = time.monotonic() + 30  # the router drops the dead one's token: it is gone
    while any(r.ok for r in bus.liveliness().get("icub/alive/simulator/main", timeout=1.0)):
        assert time.monotonic() < deadline, "the killed simulator's token stayed"
        time.sleep(0.05)
    start_service("services.simulator", "simulator", timeout=60)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, out + err
    assert "stored 6 interactions in run k (0 were there already" in out
    retried = int(out.split("were there already, ")[1].split(" retried")[0])
    assert retried >= 1  # the kill was felt
    store = ExperienceStore(path)
    items = list(store.interactions("k"))
    store.close()
    assert len(items) == 6 == len({i.key for i in items})


def check_profile(profile: dict, n: int) -> None:
    """`afford collect --profile`: the interactions it timed, the collector's calls, and
    every worker service's stages, each stage timed as often as the collection needs it."""
    assert profile["interactions"] == n and profile["workers"] == 1
    assert profile["wall_seconds"] > 0 and profile["collector_cpu_seconds"] > 0
    client = profile["client"]
    assert client["sim.act"]["count"] == n and client["perception.snapshot"]["count"] == 2 * n
    services = profile["services"]
    sim, kinect = services["simulator/main"]["stages"], services["kinect/main"]["stages"]
    perception = services["perception/main"]["stages"]
    assert sim["rpc:act"]["count"] == n and sim["physics"]["count"] > 100 * n
    assert perception["rpc:snapshot"]["count"] == 2 * n  # one frame each (the helper's):
    assert perception["detect"]["count"] == kinect["rpc:grab"]["count"] == 2 * n
    # the scene of the same placement, seen again, is not rendered again
    assert n < kinect["render"]["count"] < 2 * n
    assert kinect["noise"]["count"] == 2 * n  # but every frame has its own noise
    for service in (sim, kinect, perception):
        for name, t in service.items():
            assert t["seconds"] >= 0 and t["count"] > 0, name
    # the server's time in an op is part of the collector's time for it
    assert sim["rpc:act"]["seconds"] <= client["sim.act"]["seconds"]
    assert services["affordance/main"]["stages"]["rpc:record"]["count"] == n


def test_progress_stream_then_train_and_evaluate_over_the_bus(stack, start_service, bus, router):
    env, path, _ = stack
    messages, finished = [], threading.Event()

    def on_progress(sample) -> None:
        messages.append(msgpack.unpackb(sample.payload.to_bytes()))
        if messages[-1].get("finished"):
            finished.set()

    sub = bus.declare_subscriber("icub/experiment/progress", on_progress)
    profile_path = path.parent / "profile.json"
    try:
        collect(
            env, "--run", "p", "--objects", "3", "--placements", "2", "--profile", str(profile_path)
        )
        # the last message may land after the collector's exit under a busy CPU: 10 s is ample
        assert finished.wait(10), messages[-1:]
    finally:
        sub.undeclare()
    n = 3 * 2 * 6
    assert stored(path, "p") == n
    check_profile(json.loads(profile_path.read_text()), n)
    assert [m["header"]["seq"] for m in messages] == list(range(len(messages)))  # none lost
    assert [m["done"] for m in messages[:-1]] == list(range(1, n + 1))
    last = messages[-1]
    assert last["finished"] and last["done"] == last["total"] == n and last["run"] == "p"
    assert sum(last["labels"].values()) == n and last["workers"] == ["main"]
    assert last["header"]["schema"] == "experiment.Progress"

    check_load_run(router.endpoint, path, env, n)

    trained = call(bus, "icub/affordance/rpc", {"op": "train", "run": "p"}, timeout=120)
    assert trained["samples"] == {b: 6 for b in BEHAVIORS}
    assert (path.parent / "models" / trained["model"]).exists()
    table = call(bus, "icub/affordance/rpc", {"op": "evaluate", "run": "p"}, timeout=120)
    assert set(table["behaviors"]) | set(table["skipped"]) == set(BEHAVIORS)
    for row in table["behaviors"].values():
        assert row["samples"] == 6 and 0 <= row["min"] <= row["avg"] <= row["max"] <= 100
    store = ExperienceStore(path)
    item = next(store.interactions("p"))
    store.close()
    reply = call(bus, "icub/affordance/rpc", {"op": "predict", "features": item.before.tolist()})
    assert len(reply["a48"]) == 48 and len(reply["a8"]) == 8
    assert abs(sum(reply["behaviors"]["pull"]) - 1.0) < 1e-6


def test_a_full_store_stops_the_collection_and_loses_no_committed_row(
    start_service, router, tmp_path
):
    """The affordance service's store capped (as a full disk): the collector stops at the
    first refused record with the store's reason, every stored row is whole, and the same
    command resumes once there is room."""
    from tests.integration.conftest import start_worker_stack

    env, path, _, affordance = start_worker_stack(
        start_service, router, tmp_path, AFFORD_STORE_MAX_MB=0.1
    )
    proc = collect(env, "--run", "f", "--objects", "2", wait=False)  # 12 interactions
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 1, out + err
    assert "the store stopped the collection" in err and "is full" in err, err
    kept = stored(path, "f")
    assert 0 < kept < 12, kept
    store = ExperienceStore(path)
    rows = list(store.interactions("f"))
    store.close()
    assert len(rows) == kept and all(r.samples.shape[1] == 8 for r in rows)

    assert affordance.terminate() == 0  # room again: the service without the cap
    start_service("services.affordance", "affordance", timeout=60, AFFORD_DATA_DIR=tmp_path)
    text = collect(env, "--run", "f", "--objects", "2")
    assert f"({kept} were there already" in text, text
    assert stored(path, "f") == 12


def check_load_run(endpoint: str, path, env, n: int) -> None:
    """afford.experiment.data.load_run over the bus round-trips the stored run, and afford export's
    Parquet reads back as the same DataFrame."""
    import subprocess
    import sys
    from collections import Counter

    import numpy as np
    import pandas as pd

    from afford.experiment.data import load_run, read_parquet
    from tests.procs import REPO

    frame = load_run(endpoint, "p")
    store = ExperienceStore(path)
    try:
        items = {i.key[1:]: i for i in store.interactions("p")}
    finally:
        store.close()
    assert len(frame) == n == len(items) and frame.attrs["run"] == "p"
    assert Counter(frame["effect"]) == Counter(i.label for i in items.values())
    assert frame["effect"].dtype == "category" and frame["before.pos_x"].dtype == np.float64
    assert [c for c in frame.columns if c.startswith("adjective.")] == [
        "adjective.edgy-round",
        "adjective.short-tall",
        "adjective.thin-thick",
    ]
    keys = list(
        zip(frame["object"], frame["placement"], frame["action"], frame["seed"], strict=True)
    )
    slot = frame.attrs["layout"].index("pos_x")
    stored = np.array([items[k].effect[slot] for k in keys])
    assert np.array_equal(frame["effect.pos_x"].to_numpy(), stored)  # the store's, exactly
    assert list(frame["noun"]) == [items[k].truth.noun for k in keys]

    parquet = path.parent / "p.parquet"
    done = subprocess.run(
        [sys.executable, "-m", "afford.cli", "export", str(parquet), "--run", "p"],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    pd.testing.assert_frame_equal(read_parquet(parquet), load_run(endpoint, "p", samples=True))
