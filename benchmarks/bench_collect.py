"""Experiment throughput, training time and memory: the real stack, 1 and 2 workers.

    python benchmarks/bench_collect.py [--objects 10] [--placements 1] [--workers 1 2]
    python benchmarks/bench_collect.py --full --workers 2     # the thesis-size set

For each worker count: ``afford up --workers N`` in a fresh data folder on a free port,
``afford collect`` of the preset (timed from the first stored interaction's start, i.e.
after calibration), ``train`` on the affordance service (timed), then ``afford down``.
The resident memory (VmRSS) of every service process is read at the start of the
collection and at its end. Prints ``name value unit`` lines, then the speed-up of the
largest worker count over one.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.procs import free_port  # noqa: E402


def afford(env: dict, *args: str, timeout: float = 3600) -> str:
    proc = subprocess.run(
        [sys.executable, "-m", "afford.cli", *args],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    if proc.returncode != 0:
        raise RuntimeError(f"afford {' '.join(args)} failed:\n{proc.stdout}\n{proc.stderr}")
    return proc.stdout + proc.stderr


def rss_mib(data_dir: Path) -> dict[str, float]:
    """Resident memory of each service the launcher runs, MiB."""
    state = json.loads((data_dir / "run" / "state.json").read_text())
    out = {}
    for name, info in state["services"].items():
        try:
            status = Path(f"/proc/{info['pid']}/status").read_text()
        except (FileNotFoundError, TypeError):
            continue
        kib = int(re.search(r"VmRSS:\s+(\d+)", status).group(1))
        out[name] = kib / 1024
    return out


def bench(workers: int, collect_args: list[str]) -> dict:
    data_dir = Path(tempfile.mkdtemp(prefix=f"bench-collect-{workers}-"))
    env = dict(
        os.environ,
        AFFORD_DATA_DIR=str(data_dir),
        AFFORD_ROUTER=f"tcp/127.0.0.1:{free_port()}",
        AFFORD_LOG_LEVEL="WARNING",
    )
    afford(env, "up", "--workers", str(workers), timeout=600)
    try:
        for k in range(1, workers + 1):  # calibrate outside the timed part
            instance = [] if workers == 1 else [f"w{k}"]
            key = "/".join(["icub", "calibration", *instance, "rpc"])
            afford(env, "rpc", key, '{"op": "calibrate"}', "--timeout", "180")
        start_rss = rss_mib(data_dir)
        started = time.perf_counter()
        out = afford(env, "collect", "--run", "bench", *collect_args)
        collect_s = time.perf_counter() - started
        end_rss = rss_mib(data_dir)
        stored = int(re.search(r"stored (\d+) interactions", out).group(1))
        started = time.perf_counter()
        afford(env, "rpc", "icub/affordance/rpc", '{"op": "train"}', "--timeout", "1800")
        train_s = time.perf_counter() - started
    finally:
        afford(env, "down", timeout=120)
    return {
        "workers": workers,
        "stored": stored,
        "collect_s": collect_s,
        "per_min": 60 * stored / collect_s,
        "train_s": train_s,
        "start_rss": start_rss,
        "end_rss": end_rss,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--objects", type=int, default=10)
    parser.add_argument("--placements", type=int, default=1)
    parser.add_argument("--full", action="store_true", help="the thesis-size set (413 x 6)")
    parser.add_argument("--frames", type=int, default=1, help="Kinect frames per snapshot")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args()
    collect_args = ["--frames", str(args.frames)]
    if args.full:
        collect_args.append("--full")
    else:
        collect_args += ["--objects", str(args.objects), "--placements", str(args.placements)]
    results = []
    for workers in args.workers:
        r = bench(workers, collect_args)
        results.append(r)
        w = r["workers"]
        print(f"collect_{w}w_interactions {r['stored']} count")
        print(f"collect_{w}w_wall {r['collect_s']:.1f} s")
        print(f"collect_{w}w_rate {r['per_min']:.1f} interactions/min")
        print(f"train_{w}w {r['train_s']:.1f} s")
        total_start, total_end = sum(r["start_rss"].values()), sum(r["end_rss"].values())
        print(f"rss_{w}w_total_start {total_start:.0f} MiB")
        print(f"rss_{w}w_total_end {total_end:.0f} MiB")
        for name in r["end_rss"]:
            before = r["start_rss"].get(name, float("nan"))
            growth = 100 * (r["end_rss"][name] / before - 1)
            print(f"rss_{w}w_{name} {before:.0f} -> {r['end_rss'][name]:.0f} MiB ({growth:+.1f} %)")
    if len(results) > 1:
        one = next((r for r in results if r["workers"] == 1), None)
        most = max(results, key=lambda r: r["workers"])
        if one is not None and most is not one:
            speedup = most["per_min"] / one["per_min"]
            print(f"speedup_{most['workers']}w_over_1w {speedup:.2f} x")
    per_min = max(r["per_min"] for r in results)
    print(f"thesis_set_2478_estimate {2478 / per_min:.1f} min (at the best rate above)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
