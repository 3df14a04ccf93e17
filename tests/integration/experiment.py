"""Helpers for the tests that run the experiment: ``afford collect`` as a subprocess and
row counts of the experience store."""

from __future__ import annotations

import subprocess
import sys
import time

from services.affordance.store import ExperienceStore
from tests.procs import REPO


def stored(path, run: str) -> int:
    if not path.exists():
        return 0
    store = ExperienceStore(path)
    try:
        return store.count(run) if run in store.runs() else 0
    finally:
        store.close()


def wait_stored(path, run: str, n: int, timeout: float = 240) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        count = stored(path, run)
        if count >= n:
            return count
        time.sleep(0.2)
    raise AssertionError(f"fewer than {n} interactions stored in {timeout} s")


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
