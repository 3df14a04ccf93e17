"""A soak run: the stack collecting for hours, asked beside it; memory per service over it.

    python benchmarks/bench_soak.py [--interactions 10000] [--workers 2] [--every 10]
                                    [--data DIR] [--json soak.json]

``afford up --workers N`` on a free port in ``--data`` (default: a fresh folder; give one with
learned models and the language answers with words), then the thesis-size placements
collected over and over (``afford collect --full --run soak-K``, K = 1, 2, ... until
``--interactions`` are stored), while a second thread asks the language service "what is
object 1?" and the planner for a plan every few seconds (their errors counted: a table
being reset under them is refused, not a failure). Every ``--every`` s the resident memory
(VmRSS) of every service process and the interactions stored so far (the affordance
service's ``runs``) are sampled. Prints ``name value unit`` lines: per service its RSS after
the first 500 interactions and at the end, and the slope after them (least squares, MB per
1,000 interactions); the interactions stored per run against the set's size (none lost, none
twice: the store keys each one); the answers and refusals beside; the wall time.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from benchmarks.bench_collect import afford, rss_mib  # noqa: E402
from bus_schema.errors import RpcError  # noqa: E402
from bus_schema.planner import OffsetGoal  # noqa: E402
from services.common.bus import close_session, open_session  # noqa: E402
from services.common.client import Client  # noqa: E402
from tests.procs import free_port  # noqa: E402

SET = 2478  # interactions of one thesis-size run
WARM = 500  # the slope is taken after this many interactions


def stored(client: Client) -> dict[str, int]:
    """Interactions stored per soak run."""
    return {r.run: r.count for r in client.affordance.runs().runs if r.run.startswith("soak-")}


def sample(data: Path, client: Client, every: float, stop: threading.Event, out: list) -> None:
    """Every ``every`` s until ``stop``: (seconds, interactions stored, {service: MiB})."""
    started = time.monotonic()
    while True:
        try:
            out.append((time.monotonic() - started, sum(stored(client).values()), rss_mib(data)))
        except (FileNotFoundError, json.JSONDecodeError, RpcError):
            pass  # state.json being rewritten, or the store busy: this sample is skipped
        if stop.wait(every):
            return


def ask(client: Client, stop: threading.Event, counts: dict) -> None:
    """The language and the planner asked beside the collection, every 3 s."""
    while not stop.wait(3.0):
        for name, op in (
            ("language", lambda: client.language.ask(text="what is object 1?", timeout=120)),
            ("planner", lambda: client.planner.plan(goal=OffsetGoal(dy=0.1))),
        ):
            try:
                op()
                counts[f"{name}_answered"] = counts.get(f"{name}_answered", 0) + 1
            except RpcError as exc:
                key = f"{name}_{exc.code}"
                counts[key] = counts.get(key, 0) + 1


def slope(samples: list, name: str) -> tuple[float, float, float]:
    """(RSS after WARM, RSS at the end, least-squares slope MB per 1,000 interactions)."""
    points = [(n, rss[name]) for _, n, rss in samples if n >= WARM and name in rss]
    if len(points) < 2:
        return float("nan"), float("nan"), float("nan")
    n, mib = np.array(points, dtype=float).T
    fit = np.polyfit(n / 1000.0, mib * 1.048576, 1)  # MiB -> MB
    return float(mib[0]), float(mib[-1]), float(fit[0])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--interactions", type=int, default=10000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--every", type=float, default=10.0)
    parser.add_argument("--data", help="data folder (default: a fresh one)")
    parser.add_argument("--json", help="write the figures here")
    parser.add_argument(
        "--objects",
        type=int,
        default=0,
        help="a quick preset of N objects x 1 placement per run "
        "instead of the thesis-size set (a smoke run of the benchmark)",
    )
    args = parser.parse_args()
    size = ["--objects", str(args.objects), "--placements", "1"] if args.objects else ["--full"]
    per_run = 6 * args.objects if args.objects else SET
    data = Path(args.data or tempfile.mkdtemp(prefix="bench-soak-"))
    router = f"tcp/127.0.0.1:{free_port()}"
    env = dict(os.environ, AFFORD_DATA_DIR=str(data), AFFORD_ROUTER=router,
               AFFORD_LOG_LEVEL="WARNING")  # fmt: skip
    afford(env, "up", "--workers", str(args.workers), timeout=600)
    session = open_session(router)
    stop = threading.Event()
    samples: list = []
    counts: dict = {}
    started = time.monotonic()
    try:
        client = Client(session, "icub", timeout=60)
        threads = [
            threading.Thread(target=sample, args=(data, client, args.every, stop, samples)),
            threading.Thread(target=ask, args=(client, stop, counts)),
        ]
        for t in threads:
            t.start()
        k = 0
        while sum(stored(client).values()) < args.interactions:
            k += 1
            afford(env, "collect", *size, "--run", f"soak-{k}", timeout=7200)
            print(f"soak-{k} stored ({time.monotonic() - started:.0f} s)", file=sys.stderr)
        stop.set()
        for t in threads:
            t.join()
        runs = stored(client)
    finally:
        stop.set()
        close_session(session, 2.0)
        afford(env, "down", timeout=120)
    wall = time.monotonic() - started
    total = sum(runs.values())
    figures = {"interactions": total, "runs": runs, "wall_s": wall, "asks": counts,
               "samples": len(samples), "services": {}}  # fmt: skip
    print(f"soak_interactions {total} ({len(runs)} runs, {wall / 60:.1f} min)")
    for run, n in sorted(runs.items()):
        print(f"soak_{run} {n} of {per_run} stored ({'none lost' if n == per_run else 'LOST'})")
    for key, n in sorted(counts.items()):
        print(f"soak_asked_{key} {n}")
    names = sorted({name for _, _, rss in samples for name in rss})
    for name in names:
        warm, end, per = slope(samples, name)
        figures["services"][name] = {"after_warm_mib": warm, "end_mib": end, "mb_per_1000": per}
        print(f"soak_rss_{name} {warm:.0f} -> {end:.0f} MiB after {WARM}; "
              f"slope {per:+.2f} MB per 1,000 interactions")  # fmt: skip
    figures["rss"] = samples
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
