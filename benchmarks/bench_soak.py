"""A soak run: the stack collecting for hours, asked beside it; memory per service over it.

    python benchmarks/bench_soak.py [--interactions 10000] [--workers 2] [--every 10]
                                    [--data DIR] [--json soak.json] [--trace router,affordance]
                                    [--warm 500] [--window 250]

``afford up --workers N`` on a free port in ``--data`` (default: a fresh folder; give one with
learned models and the language answers with words), then the thesis-size placements
collected over and over (``afford collect --full --run soak-K``, K = 1, 2, ... until
``--interactions`` are stored), while a second thread asks the language service "what is
object 1?" and the planner for a plan every few seconds (their errors counted: a table
being reset under them is refused, not a failure). Every ``--every`` s the resident memory
(VmRSS) of every service process and the interactions stored so far (the affordance
service's ``runs``) are sampled. Prints ``name value unit`` lines: per service its RSS after
the first 500 interactions and at the end, and the slope after them (least squares, MB per
1,000 interactions); the medians of its samples over the ``--window`` interactions after
those and over the last ones (a single sample falls mid-frame or between frames); the
interactions stored per run against the set's size (none lost, none twice: the store keys
each one); the answers and refusals beside; the wall time.

Beside the resident size, each sample asks every instance's ``stats`` for its C heap (glibc's
live bytes: growth there is memory held, growth of the resident size alone is the allocator
keeping pages) and the slope of that is printed too. ``--trace SERVICES`` starts those
services with their Python allocations traced (``AFFORD_TRACE_MEMORY``, tracemalloc), takes a
snapshot of each after the first 500 interactions and one at the end, and prints the
allocation sites that grew most between the two, each with its innermost frames in this
repository (what the growth is) and its traced total beside the heap's (how much of it is
Python's).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import threading
import time
import tracemalloc
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from benchmarks.bench_collect import afford, rss_mib  # noqa: E402
from bus_schema import keys  # noqa: E402
from bus_schema.errors import RpcError  # noqa: E402
from bus_schema.planner import OffsetGoal  # noqa: E402
from bus_schema.rpc import Stats, StatsReply  # noqa: E402
from services.common.bus import alive_instances, close_session, open_session  # noqa: E402
from services.common.client import Client, call  # noqa: E402
from tests.procs import free_port  # noqa: E402

SET = 2478  # interactions of one thesis-size run
WARM = 500  # the slope is taken after this many interactions


def stored(client: Client) -> dict[str, int]:
    """Interactions stored per soak run."""
    return {r.run: r.count for r in client.affordance.runs().runs if r.run.startswith("soak-")}


def stats_all(session, trace: str = "") -> dict[str, StatsReply]:
    """``service/instance`` -> its stats reply (with ``trace``, each traced one's snapshot)."""
    out = {}
    for service, instance in alive_instances(session, "icub"):
        try:
            out[f"{service}/{instance}"] = call(
                session, keys.rpc(service, "icub", instance), Stats(trace=trace), StatsReply,
                timeout=60.0,
            )  # fmt: skip
        except RpcError:
            continue  # an instance going down between the token and the call
    return out


def sample(
    data: Path,
    client: Client,
    every: float,
    stop: threading.Event,
    out: list,
    snaps: dict,
    warm: int,
) -> None:
    """Every ``every`` s until ``stop``: (seconds, interactions stored, {service: RSS MiB},
    {instance: C heap live MiB}, {instance: C heap free MiB}, {part: {service: MiB}}, the
    resident size's parts); the ``warm`` snapshots once
    ``warm`` interactions are stored."""
    started = time.monotonic()
    while True:
        try:
            n = sum(stored(client).values())
            if n >= warm and "warm" not in snaps:
                snaps["warm"] = stats_all(client.session, trace="warm")
            heaps, free = {}, {}
            for k, r in stats_all(client.session).items():
                heaps[k], free[k] = r.heap_mb, r.heap_free_mb
            parts = {f: rss_mib(data, f) for f in ("RssAnon", "RssFile", "RssShmem")}
            out.append((time.monotonic() - started, n, rss_mib(data), heaps, free, parts))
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


def slope(samples: list, name: str, warm: int, field: int = 2) -> tuple[float, float, float]:
    """(MiB after ``warm`` interactions, MiB at the end, least-squares slope MB per 1,000
    interactions) of sample field 2 (RSS per service), 3 (C heap live per instance) or 4
    (C heap free)."""
    points = [(s[1], s[field][name]) for s in samples if s[1] >= warm and name in s[field]]
    if len(points) < 2:
        return float("nan"), float("nan"), float("nan")
    n, mib = np.array(points, dtype=float).T
    fit = np.polyfit(n / 1000.0, mib * 1.048576, 1)  # MiB -> MB
    return float(mib[0]), float(mib[-1]), float(fit[0])


REPO_DIRS = ("services/", "core/", "bus_schema/", "sim/", "afford/")


def where(trace: tracemalloc.Traceback) -> str:
    """An allocation site: the innermost frame, and the innermost three in this repository."""
    frames = list(trace)  # most recent call last
    inner = f"{frames[-1].filename.rsplit('site-packages/', 1)[-1]}:{frames[-1].lineno}"
    ours = [
        f"{f.filename.split(str(REPO) + '/', 1)[-1]}:{f.lineno}"
        for f in reversed(frames)
        if f.filename.startswith(str(REPO)) and any(d in f.filename for d in REPO_DIRS)
    ][:3]
    return inner + (" <- " + " <- ".join(ours) if ours else "")


def grown(warm: str, end: str, top: int = 6) -> list[tuple[float, int, str]]:
    """(MiB grown, blocks grown, site) of the ``top`` sites that grew most between two
    tracemalloc snapshots."""
    before = tracemalloc.Snapshot.load(warm)
    after = tracemalloc.Snapshot.load(end)
    diff = sorted(after.compare_to(before, "traceback"), key=lambda d: -d.size_diff)
    return [(d.size_diff / 2**20, d.count_diff, where(d.traceback)) for d in diff[:top]]


def windows(samples: list, name: str, warm: int, width: int) -> tuple[float, float]:
    """(median RSS MiB of the samples taken from ``warm`` to ``warm + width`` interactions,
    median of those of the last ``width``): one sample lands mid-frame or between frames,
    10-20 MiB apart on a perception, where a window's median does not."""
    points = [(s[1], s[2][name]) for s in samples if name in s[2]]
    if not points:
        return float("nan"), float("nan")
    last = max(n for n, _ in points)
    first = [mib for n, mib in points if warm <= n < warm + width]
    end = [mib for n, mib in points if n > last - width]
    median = lambda xs: float(np.median(xs)) if xs else float("nan")  # noqa: E731
    return median(first), median(end)


def memory_figures(samples: list, snaps: dict, warm: int, figures: dict, width: int) -> None:
    """Per service: the resident size's slope after ``warm`` interactions and which part of
    it grows, the C heap's, and (traced) the Python allocation sites that grew; printed and
    put in ``figures["services"]``."""
    names = sorted({name for s in samples for name in s[2]})
    for name in names:
        after, end, per = slope(samples, name, warm)
        figures["services"][name] = {"after_warm_mib": after, "end_mib": end, "mb_per_1000": per}
        print(f"soak_rss_{name} {after:.0f} -> {end:.0f} MiB after {warm}; "
              f"slope {per:+.2f} MB per 1,000 interactions")  # fmt: skip
    for name in names:
        first, end = windows(samples, name, warm, width)
        figures["services"][name].update(window_first_mib=first, window_end_mib=end)
        print(f"soak_rss_window_{name} {first:.1f} -> {end:.1f} MiB "
              f"({100 * (end / first - 1):+.1f} %; medians of the samples over interactions "
              f"{warm}-{warm + width} and the last {width})")  # fmt: skip
    for name in names:  # which part of the resident size grows
        parts = []
        for part in ("RssAnon", "RssFile", "RssShmem"):
            series = [(s[0], s[1], s[5][part]) for s in samples]
            first, last, per = slope(series, name, warm)
            figures["services"][name][f"{part}_mb_per_1000"] = per
            parts.append(f"{part} {first:.0f} -> {last:.0f} MiB ({per:+.2f})")
        print(f"soak_rss_parts_{name} " + ", ".join(parts))
    for name in sorted({name for s in samples for name in s[3]}):
        after, end, per = slope(samples, name, warm, field=3)
        figures["services"].setdefault(name, {})["heap_mb_per_1000"] = per
        free = slope(samples, name, warm, field=4)
        figures["services"][name]["heap_free_mb_per_1000"] = free[2]
        print(f"soak_heap_{name} {after:.0f} -> {end:.0f} MiB C heap live after {warm}; "
              f"slope {per:+.2f} MB per 1,000 interactions; free in the heap {free[0]:.0f} "
              f"-> {free[1]:.0f} MiB, {free[2]:+.2f}")  # fmt: skip
    for name, reply in sorted(snaps.get("end", {}).items()):
        first = snaps.get("warm", {}).get(name)
        if not reply.trace_file or first is None or not first.trace_file:
            continue
        print(f"soak_traced_{name} Python {first.traced_mb:.1f} -> {reply.traced_mb:.1f} MiB, "
              f"C heap {first.heap_mb:.1f} -> {reply.heap_mb:.1f} MiB")  # fmt: skip
        sites = grown(first.trace_file, reply.trace_file)
        figures["services"].setdefault(name, {})["grew_at"] = sites
        for mib, count, site in sites:
            print(f"soak_grew_{name} {mib:+.2f} MiB ({count:+d} blocks) at {site}")


def parse_args() -> argparse.Namespace:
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
    parser.add_argument(
        "--warm", type=int, default=WARM, help="interactions before the slope is taken"
    )
    parser.add_argument(
        "--window",
        type=int,
        default=250,
        help="interactions whose samples' median is a service's size after --warm and at the end",
    )
    parser.add_argument(
        "--trace",
        default="",
        help="services whose Python allocations are traced (comma-separated, or all): "
        "the sites that grew after the first 500 interactions are printed",
    )
    return parser.parse_args()


def main() -> int:
    args = parse_args()
    size = ["--objects", str(args.objects), "--placements", "1"] if args.objects else ["--full"]
    per_run = 6 * args.objects if args.objects else SET
    data = Path(args.data or tempfile.mkdtemp(prefix="bench-soak-"))
    router = f"tcp/127.0.0.1:{free_port()}"
    env = dict(os.environ, AFFORD_DATA_DIR=str(data), AFFORD_ROUTER=router,
               AFFORD_LOG_LEVEL="WARNING")  # fmt: skip
    if args.trace:
        env["AFFORD_TRACE_MEMORY"] = args.trace
    afford(env, "up", "--workers", str(args.workers), timeout=600)
    session = open_session(router)
    stop = threading.Event()
    samples: list = []
    snaps: dict = {}
    counts: dict = {}
    started = time.monotonic()
    try:
        client = Client(session, "icub", timeout=60)
        threads = [
            threading.Thread(
                target=sample, args=(data, client, args.every, stop, samples, snaps, args.warm)
            ),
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
        if args.trace:
            snaps["end"] = stats_all(session, trace="end")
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
    memory_figures(samples, snaps, args.warm, figures, args.window)
    figures["rss"] = samples
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
