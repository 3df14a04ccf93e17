"""Learning's memory beside the running stack, with the learner's worker processes bounded.

    python benchmarks/bench_learn_memory.py --data DIR [--processes 4 2 1] [--workers 2]
                                           [--seeds 1]

For each ``--processes`` value: ``afford up --workers N`` on a free port with
``AFFORD_LEARN_PROCESSES`` set to it, then ``afford learn --seeds K`` on the data folder's
newest run (it needs a collected run: a thesis-size one for the figures of docs/testing.md),
while the resident memory of every process of the stack (the services and their children:
the concept service's learner workers) is summed every 0.5 s; then ``afford down``. Prints
per value: the idle stack's sum before learning, the peak sum while learning and the
concept service's own peak with its workers, and the learning's wall time, as ``name value
unit`` lines. The data folder's models are rewritten (the same seed gives the same ones).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import psutil

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from benchmarks.bench_collect import afford  # noqa: E402
from tests.procs import free_port  # noqa: E402


def tree_mib(data: Path) -> dict[str, float]:
    """Each service's resident MiB with its children's (a learner's workers) added."""
    state = json.loads((data / "run" / "state.json").read_text())
    out = {}
    for name, info in state["services"].items():
        try:
            process = psutil.Process(info["pid"])
            rss = process.memory_info().rss
            for child in process.children(recursive=True):
                try:
                    rss += child.memory_info().rss
                except psutil.Error:
                    continue
        except (psutil.Error, TypeError):
            continue
        out[name] = rss / 2**20
    return out


def watch(data: Path, stop: threading.Event, peaks: dict) -> None:
    while not stop.wait(0.5):
        try:
            now = tree_mib(data)
        except (FileNotFoundError, json.JSONDecodeError):
            continue  # state.json being rewritten
        peaks["total"] = max(peaks.get("total", 0.0), sum(now.values()))
        for name, mib in now.items():
            peaks[name] = max(peaks.get(name, 0.0), mib)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--processes", type=int, nargs="+", default=[2, 1])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seeds", type=int, default=1)
    args = parser.parse_args()
    data = Path(args.data)
    for processes in args.processes:
        router = f"tcp/127.0.0.1:{free_port()}"
        env = dict(os.environ, AFFORD_DATA_DIR=str(data), AFFORD_ROUTER=router,
                   AFFORD_LOG_LEVEL="WARNING", AFFORD_LEARN_PROCESSES=str(processes))  # fmt: skip
        afford(env, "up", "--workers", str(args.workers), timeout=600)
        stop, peaks = threading.Event(), {}
        try:
            time.sleep(5.0)  # the stack idle: what it holds before learning
            idle = sum(tree_mib(data).values())
            watcher = threading.Thread(target=watch, args=(data, stop, peaks))
            watcher.start()
            started = time.monotonic()
            learned = subprocess.run(
                [sys.executable, "-m", "afford.cli", "learn", "--seeds", str(args.seeds)],
                cwd=REPO, env=env, capture_output=True, text=True, timeout=7200,
            )  # fmt: skip
            wall = time.monotonic() - started
            if learned.returncode != 0:
                raise RuntimeError(f"afford learn failed:\n{learned.stdout}\n{learned.stderr}")
        finally:
            stop.set()
            afford(env, "down", timeout=120)
        label = f"learn_processes{processes}"
        print(f"{label}_idle_stack {idle / 1024:.2f} GiB")
        print(f"{label}_peak {peaks['total'] / 1024:.2f} GiB (the stack and the workers summed)")
        print(f"{label}_concept_peak {peaks.get('concept', 0.0) / 1024:.2f} GiB (with its workers)")
        print(f"{label}_affordance_peak {peaks.get('affordance', 0.0) / 1024:.2f} GiB")
        print(f"{label}_wall {wall:.0f} s (afford learn --seeds {args.seeds})", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
