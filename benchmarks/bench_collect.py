"""Experiment throughput, training time and memory: the real stack, 1 and 2 workers.

    python benchmarks/bench_collect.py [--objects 10] [--placements 1] [--workers 1 2]
    python benchmarks/bench_collect.py --full --workers 2     # the thesis-size set

For each worker count: ``afford up --workers N`` in a fresh data folder on a free port,
``afford collect --profile`` of the preset (timed from just before the first interaction
to the last, i.e. after calibration), ``train`` on the affordance service (timed), then
``afford down``. The profile (``afford.experiment.profile``) says per interaction where the
time went: the collector's time in each op, and each service's CPU and its stages (the simulator's
physics, the Kinect's render and noise, perception's detection, every op's server time).
The resident memory (VmRSS) of every service process is sampled every ``--every`` s from
start to end. Prints ``name value unit`` lines, then the speed-up of the largest worker
count over one.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from afford.experiment import profile as profiling  # noqa: E402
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


def rss_mib(data_dir: Path, field: str = "VmRSS") -> dict[str, float]:
    """Resident memory of each service the launcher runs, MiB: ``VmRSS``, or one of its
    parts from /proc/PID/status (``RssAnon``: heaps and anonymous maps; ``RssFile``: the
    pages of mapped files, its libraries' code among them; ``RssShmem``: shared memory)."""
    state = json.loads((data_dir / "run" / "state.json").read_text())
    out = {}
    for name, info in state["services"].items():
        try:
            status = Path(f"/proc/{info['pid']}/status").read_text()
        except (FileNotFoundError, TypeError):
            continue
        kib = int(re.search(rf"{field}:\s+(\d+)", status).group(1))
        out[name] = kib / 1024
    return out


def sample_rss(data_dir: Path, every: float, stop: threading.Event, out: list) -> None:
    """Every ``every`` s until ``stop``: (seconds since start, {service: MiB})."""
    started = time.monotonic()
    while True:
        try:
            out.append((time.monotonic() - started, rss_mib(data_dir)))
        except (FileNotFoundError, json.JSONDecodeError):
            pass  # the launcher was rewriting state.json: this sample is skipped, not guessed
        if stop.wait(every):
            return


def bench(workers: int, collect_args: list[str], every: float) -> dict:
    data_dir = Path(tempfile.mkdtemp(prefix=f"bench-collect-{workers}-"))
    env = dict(
        os.environ,
        AFFORD_DATA_DIR=str(data_dir),
        AFFORD_ROUTER=f"tcp/127.0.0.1:{free_port()}",
        AFFORD_LOG_LEVEL="WARNING",
    )
    afford(env, "up", "--workers", str(workers), timeout=600)
    profile_path = data_dir / "profile.json"
    samples: list = []
    stop = threading.Event()
    sampler = threading.Thread(target=sample_rss, args=(data_dir, every, stop, samples))
    try:
        sampler.start()
        afford(env, "collect", "--run", "bench", "--profile", str(profile_path), *collect_args)
        stop.set()
        sampler.join()
        profile = json.loads(profile_path.read_text())
        started = time.perf_counter()
        afford(env, "rpc", "icub/affordance/rpc", '{"op": "train"}', "--timeout", "1800")
        train_s = time.perf_counter() - started
    finally:
        stop.set()
        afford(env, "down", timeout=120)
    stored = profile["interactions"]
    return {
        "workers": workers,
        "stored": stored,
        "collect_s": profile["wall_seconds"],
        "per_min": 60 * stored / profile["wall_seconds"],
        "train_s": train_s,
        "profile": profile,
        "rss": samples,
        "data_dir": str(data_dir),
    }


def memory_lines(w: int, samples: list, stored: int, wall: float) -> list[str]:
    """Summed and per-service resident memory: at the start, after the first 100
    interactions (estimated from the mean rate), at the end; each service's growth."""
    if not samples:
        return [f"rss_{w}w none sampled"]
    first, last = samples[0][1], samples[-1][1]
    t100 = wall * min(100, stored) / max(stored, 1)
    after100 = next((r for t, r in samples if t >= t100), last)
    out = [
        f"rss_{w}w_total_start {sum(first.values()):.0f} MiB",
        f"rss_{w}w_total_after_100 {sum(after100.values()):.0f} MiB",
        f"rss_{w}w_total_end {sum(last.values()):.0f} MiB",
        f"rss_{w}w_samples {len(samples)} (every {samples[1][0] - samples[0][0]:.0f} s)"
        if len(samples) > 1
        else f"rss_{w}w_samples 1",
    ]
    for name in sorted(last):
        base = after100.get(name, float("nan"))
        peak = max(r.get(name, 0.0) for _, r in samples)
        growth = 100 * (last[name] / base - 1)
        out.append(
            f"rss_{w}w_{name} {first.get(name, float('nan')):.0f} / {base:.0f} / "
            f"{last[name]:.0f} MiB (start / after 100 / end; peak {peak:.0f}; "
            f"{growth:+.1f} % since 100)"
        )
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--objects", type=int, default=10)
    parser.add_argument("--placements", type=int, default=1)
    parser.add_argument("--full", action="store_true", help="the thesis-size set (413 x 6)")
    parser.add_argument("--frames", type=int, default=1, help="Kinect frames per snapshot")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--every", type=float, default=10.0, help="memory sample period, s")
    args = parser.parse_args()
    collect_args = ["--frames", str(args.frames)]
    if args.full:
        collect_args.append("--full")
    else:
        collect_args += ["--objects", str(args.objects), "--placements", str(args.placements)]
    results = []
    for workers in args.workers:
        r = bench(workers, collect_args, args.every)
        results.append(r)
        w = r["workers"]
        print(f"collect_{w}w_interactions {r['stored']} count")
        print(f"collect_{w}w_wall {r['collect_s']:.1f} s")
        print(f"collect_{w}w_rate {r['per_min']:.1f} interactions/min")
        print(f"train_{w}w {r['train_s']:.1f} s")
        print(f"profile_{w}w (per interaction; {r['data_dir']}/profile.json):")
        print("\n".join("  " + line for line in profiling.lines(r["profile"])))
        print("\n".join(memory_lines(w, r["rss"], r["stored"], r["collect_s"])), flush=True)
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
