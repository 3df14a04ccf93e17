"""``afford collect`` over the real services: a quick preset, then kill -9 and resume."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from services.affordance.store import ExperienceStore
from tests.procs import REPO


@pytest.fixture
def stack(start_service, router, tmp_path):
    env = {"AFFORD_DATA_DIR": tmp_path}
    start_service("services.simulator", "simulator", timeout=60)
    start_service("services.kinect", "kinect", timeout=60, AFFORD_RATE_HZ=5)
    start_service("services.calibration", "calibration", timeout=60, **env)
    start_service("services.perception", "perception", timeout=60)
    full_env = dict(os.environ, PYTHONPATH=str(REPO), AFFORD_DATA_DIR=str(tmp_path), **router.env)
    return full_env, tmp_path / "experience.sqlite"


def collect(env, *args, wait=True):
    argv = [
        sys.executable,
        "-m",
        "afford.cli",
        "collect",
        "--objects",
        "1",
        "--placements",
        "1",
        "--frames",
        "1",
        *args,
    ]
    proc = subprocess.Popen(
        argv, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    if wait:
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, out + err
        return out + err
    return proc


def test_quick_collect_then_kill_9_and_resume_stores_each_interaction_once(stack):
    env, path = stack
    proc = collect(env, "--run", "r", wait=False)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:  # kill it after at least two interactions are stored
        if path.exists():
            store = ExperienceStore(path)
            stored = store.count("r") if "r" in store.runs() else 0
            store.close()
            if stored >= 2:
                break
        time.sleep(0.2)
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
