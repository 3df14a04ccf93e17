"""Faults during a collection run on a stack the launcher runs (`afford up`, the real
compose.yaml): kill -9 of each worker service in turn, and of the router; the launcher
restarts what died, the clients reconnect, and the run completes with every planned
interaction stored exactly once."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from services.affordance.store import ExperienceStore
from tests.integration.experiment import stored, wait_stored
from tests.integration.test_launcher import Afford
from tests.procs import REPO

pytestmark = pytest.mark.timeout(900)

WORKERS = ("simulator", "kinect", "calibration", "perception")
SERVICES = (*WORKERS, "affordance", "concept", "planner", "language")


@pytest.fixture
def launched(tmp_path):
    """`afford up` of the whole stack (router and eight services), on a private port and
    data folder; `afford down` after, whatever happened."""
    afford = Afford(tmp_path)
    afford.env.pop("AFFORD_COMPOSE")  # the real compose.yaml
    afford.env["AFFORD_RATE_HZ"] = "5"
    try:
        up = afford("up", timeout=300)
        assert up.returncode == 0, up.stdout + up.stderr
        yield afford, tmp_path
    finally:
        down = afford("down", timeout=120)
        assert down.returncode == 0, down.stdout + down.stderr


def start_collect(afford: Afford, run: str, objects: int) -> subprocess.Popen:
    argv = [sys.executable, "-m", "afford.cli", "collect", "--run", run, "--frames", "1"]
    argv += ["--objects", str(objects), "--placements", "1"]
    return subprocess.Popen(
        argv, cwd=REPO, env=afford.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )


def kill_and_wait_restart(afford: Afford, label: str, timeout: float = 90) -> None:
    """kill -9 the service's process; return once the launcher has it up again."""
    before = afford.state()["services"][label]
    os.kill(before["pid"], signal.SIGKILL)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        now = afford.state()["services"][label]
        if now["restarts"] > before["restarts"] and now["status"] == "up":
            return
        time.sleep(0.2)
    raise AssertionError(f"{label} was not restarted within {timeout} s: {now}")


def check_run(path: Path, run: str, expected: int) -> None:
    store = ExperienceStore(path)
    try:
        items = list(store.interactions(run))
    finally:
        store.close()
    assert len(items) == expected == len({i.key for i in items})
    assert all(item.samples.shape[1] == 8 for item in items)


@contextlib.contextmanager
def collecting(afford: Afford, run: str, objects: int):
    """`afford collect` running in the background; killed on the way out if still running."""
    proc = start_collect(afford, run, objects)
    try:
        yield proc
    finally:
        if proc.poll() is None:
            proc.kill()


def finish(proc: subprocess.Popen) -> str:
    out, _ = proc.communicate(timeout=600)
    assert proc.returncode == 0, out
    return out


def test_each_service_killed_in_turn_is_restarted_and_nothing_is_lost(launched):
    afford, data = launched
    path = data / "experience.sqlite"
    with collecting(afford, "f", objects=5) as proc:  # 30 interactions
        count = wait_stored(path, "f", 2)
        for service in SERVICES:
            kill_and_wait_restart(afford, service)
            count = wait_stored(path, "f", count + 2)
        out = finish(proc)
    assert "stored 30 interactions in run f (0 were there already" in out, out
    check_run(path, "f", 30)
    restarts = {s: afford.state()["services"][s]["restarts"] for s in SERVICES}
    assert all(n == 1 for n in restarts.values()), restarts
    for service in SERVICES:  # each answers again
        pong = afford("ping", service, "--count", "1")
        assert pong.returncode == 0, pong.stdout + pong.stderr


def test_the_router_killed_mid_run_is_restarted_and_every_client_reconnects(launched):
    afford, data = launched
    path = data / "experience.sqlite"
    with collecting(afford, "r", objects=2) as proc:  # 12 interactions
        count = wait_stored(path, "r", 2)
        kill_and_wait_restart(afford, "router")
        wait_stored(path, "r", count + 2)
        out = finish(proc)
    assert "stored 12 interactions in run r (0 were there already" in out, out
    check_run(path, "r", 12)
    listed = afford("list")  # every service's token is back on the new router
    assert listed.returncode == 0, listed.stderr
    for service in ("router", *SERVICES):
        assert f"icub/alive/{service}/main" in listed.stdout, listed.stdout
    assert stored(path, "r") == 12
