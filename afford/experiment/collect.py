"""``afford collect`` and ``afford export``: run the experiment on the live workers, store it."""

from __future__ import annotations

import dataclasses
import os
import sys
import time
from pathlib import Path

import zenoh

from afford.bus import introspect
from afford.experiment import profile as profiling
from afford.experiment.collector import Worker, collect, plan, plan_tools, workers
from afford.experiment.progress import Reporter
from bus_schema import keys
from bus_schema.affordance import (
    TOOL_PREFIX,
    UNIFORM_SUFFIX,
    is_uniform_run,
    tools_run,
)
from bus_schema.errors import RpcError
from bus_schema.experiment import Progress as ProgressMsg
from bus_schema.sim import PlacementEntry
from core.experience import write_csv, write_parquet
from core.features import LAYOUT
from services.common.bus import StreamPublisher
from services.common.client import Client
from services.common.experience import iter_run

#: placements of each object a thesis-size tool run pushes with tools: every one of the
#: uniform set's (about 12 each, 413 in all: 1,239 pushes), which covers the table near, at and
#: beyond a tool's reach on both sides, as the margin set (made to keep the hand's reach
#: unambiguous) does not
TOOL_PLACEMENTS = 12


@dataclasses.dataclass(frozen=True)
class CollectSettings:
    """What a collection collects: ``afford collect``'s options, the main job's preset."""

    run: str | None = None  # default: seed<N>-quick or -full (+ -uniform, -tools)
    seed: int = 0
    objects: int = 2  # the quick preset: the first N objects (``preset_objects``)
    placements: int = 1  # the quick preset: placements of each
    full: bool = False  # the thesis-size set (413 x 6)
    uniform: bool = False  # placements drawn uniformly over the table, no margins
    frames: int = 1  # Kinect frames per snapshot (averaged)
    tools: bool = False  # the tool pushes (their own run)
    tool: tuple[str, ...] | None = None  # with ``tools``: only these (default: all)
    tool_placements: int | None = None  # with ``tools`` and ``full``: the first K of each
    profile: Path | None = None  # write where the time went here
    engine: str | None = None  # every worker must run this physics engine (None: any)

    def run_name(self) -> str:
        run = self.run or f"seed{self.seed}-{'full' if self.full else 'quick'}"
        return run + (UNIFORM_SUFFIX if self.uniform and not is_uniform_run(run) else "")

    @property
    def uniform_placements(self) -> bool:
        """Whether the run takes the uniform placements: asked for, or a thesis-size tool
        run (``TOOL_PLACEMENTS`` of each object of them)."""
        return self.uniform or (self.tools and self.full)

    def record(self) -> dict:
        """The settings the store keeps with the run."""
        return {
            "seed": self.seed,
            "full": self.full,
            "frames": self.frames,
            "uniform": self.uniform_placements,
        }


def preset_objects(catalogue: list[dict], n: int) -> list[str]:
    """The quick preset's ``n`` objects: the nouns in turn (a ball, a box, a cup, a
    cylinder, another ball, ...), each noun's objects by name, so that even a small preset
    has every noun the noun learners need."""
    by_noun: dict[str, list[str]] = {}
    for entry in sorted(catalogue, key=lambda e: e.name):
        by_noun.setdefault(entry.noun, []).append(entry.name)
    order = []
    for k in range(max(len(v) for v in by_noun.values())):
        order += [names[k] for _, names in sorted(by_noun.items()) if k < len(names)]
    return order[:n]


def choose_placements(first, settings: CollectSettings) -> list[PlacementEntry]:
    """The placements the collection takes from the simulator's set (computed, minutes,
    when the shipped set is stale for the code, else read at once)."""
    reply = first.placements(seed=settings.seed, uniform=settings.uniform_placements, timeout=900)
    placements = reply.placements
    if settings.tools and settings.full:  # the first K of each object of the uniform set
        per = settings.tool_placements or TOOL_PLACEMENTS
        return [p for p in placements if p.index < per]
    if settings.full:
        return placements
    chosen = []
    for name in preset_objects(first.catalogue().objects, settings.objects):
        mine = [p for p in placements if p.name == name and p.reachable]
        chosen += mine[: settings.placements]
    return chosen


def plan_run(first, settings: CollectSettings):
    """The run's name, layout, settings kept and tasks; a ``ValueError`` names a tool that is
    none."""
    placements = choose_placements(first, settings)
    run, layout, record = settings.run_name(), LAYOUT, settings.record()
    if not settings.tools:
        return run, layout, record, plan(placements, settings.seed)
    entries = first.catalogue(extras=True).objects  # the hooks too
    known = sorted(e.name for e in entries if e.tool)
    hooks = sorted(e.name for e in entries if e.hook)
    held = list(settings.tool or known + hooks)
    bad = [n for n in held if n not in known + hooks]
    if bad:
        raise ValueError(f"not a tool: {bad}; tools: {known}, hooks: {hooks}")
    record["tools"] = held
    layout = LAYOUT + [TOOL_PREFIX + n for n in LAYOUT]
    pushers, pullers = [n for n in held if n in known], [n for n in held if n in hooks]
    return tools_run(run), layout, record, plan_tools(placements, pushers, settings.seed, pullers)


class Announcer:
    """The collection's progress: a bar here and ``icub/experiment/progress`` on the bus."""

    def __init__(self, session: zenoh.Session, robot: str, run: str, total: int, names):
        self.run, self.names = run, names
        self.stream = StreamPublisher(
            session, keys.experiment_progress(robot), ProgressMsg, f"experiment/{os.getpid()}"
        )
        self.bar = Reporter(total, f"collect {run}")

    def publish(self, progress, finished: bool = False) -> None:
        self.stream.publish(
            run=self.run,
            done=progress.done,
            total=progress.total,
            skipped=progress.skipped,
            failed=progress.failed,
            unseen=progress.unseen,
            rate=round(progress.rate, 4),
            eta=round(progress.eta, 1),
            labels=dict(progress.labels),
            workers=self.names,
            finished=finished,
        )

    def show(self, progress) -> None:
        self.bar.update(progress.done, progress.summary())
        self.publish(progress)

    def finish(self, progress) -> None:
        self.publish(progress, finished=True)
        self.stream.undeclare()


def cmd_collect(session: zenoh.Session, config, settings: CollectSettings) -> int:
    instances = workers(session, config.robot)
    if not instances:
        print(
            "no workers: a simulator and a perception service must be up (`afford up`)",
            file=sys.stderr,
        )
        return 1
    client = Client(session, config.robot)
    try:
        run, layout, record, tasks = plan_run(client.of(instances[0]).sim, settings)
    except ValueError as exc:
        print(f"afford collect: {exc}", file=sys.stderr)
        return 2
    # each worker's physics engine, kept with the run (a run may mix engines)
    record["engines"] = {i or keys.MAIN: client.of(i).sim.info().engine for i in instances}
    other = {i: e for i, e in record["engines"].items() if settings.engine not in (None, e)}
    if other:
        print(f"afford collect: --engine {settings.engine}, but worker(s) {other} run another "
              "(`afford up --engine ...` starts them)", file=sys.stderr)  # fmt: skip
        return 2
    try:
        client.affordance.begin_run(run=run, layout=layout, config=record)
        store = client.affordance.runs().store
    except RpcError as exc:
        print(f"afford collect: the affordance service keeps the store: {exc}", file=sys.stderr)
        return 1
    print(
        f"run {run}: {len(tasks)} interactions on {len(instances)} worker(s) "
        f"{[i or 'main' for i in instances]}; store {store} (affordance service)",
        file=sys.stderr,
    )
    for instance in instances:
        rms = Worker(client, instance, settings.frames).calibrate()
        print(f"calibrated {instance or 'main'}: rms {1000 * rms:.1f} mm", file=sys.stderr)
    names = [i or keys.MAIN for i in instances]
    announcer = Announcer(session, config.robot, run, len(tasks), names)
    polled = introspect.poll(session, config.robot, 10.0) if settings.profile else {}
    started, cpu = time.monotonic(), time.process_time()
    try:
        progress = collect(
            client, run, tasks, instances, frames=settings.frames, on_progress=announcer.show
        )
    except RuntimeError as exc:  # no worker made progress for too long: stop, resumable
        print(f"afford collect: {exc}\nrun the same command again to resume", file=sys.stderr)
        return 1
    finally:
        announcer.bar.close()
    announcer.finish(progress)
    if settings.profile:
        since = (polled, time.monotonic() - started, time.process_time() - cpu)
        write_profile(session, config.robot, settings.profile, progress, len(instances), since)
    return summarise(client, run, progress)


def write_profile(session, robot: str, path: Path, progress, n_workers: int, since) -> None:
    """``--profile``: where the collection's time went, written and printed."""
    polled, wall, cpu = since
    services = profiling.service_delta(polled, introspect.poll(session, robot, 10.0))
    stored = progress.done - progress.skipped
    report = profiling.build(
        wall, stored, n_workers, profiling.client_totals(progress.latency()), services
    )
    report["collector_cpu_seconds"] = cpu
    profiling.write(report, path)
    print("\n".join(profiling.lines(report)), file=sys.stderr)
    print(f"profile written to {path}", file=sys.stderr)


def summarise(client: Client, run: str, progress) -> int:
    """What was stored and abandoned, and the collection's RPC latency; the exit status."""
    for line in progress.abandoned:
        print(f"abandoned after repeated errors: {line}", file=sys.stderr)
    count = next(r.count for r in client.affordance.runs().runs if r.run == run)
    print(
        f"stored {count} interactions in run {run} "
        f"({progress.skipped} were there already, {progress.failed} retried after an error, "
        f"{progress.unseen} not seen by perception)"
    )
    timed = progress.latency()
    if timed:
        print("RPC latency of the collection, ms (op: calls p50 p99 max):", file=sys.stderr)
        for op, t in timed.items():
            print(
                f"  {op:<22} {t['n']:>6} {t['p50']:>8.1f} {t['p99']:>8.1f} {t['max']:>8.1f}",
                file=sys.stderr,
            )
    return 1 if progress.abandoned else 0


def cmd_export(session: zenoh.Session, config, output, run: str = "") -> int:
    """Fetch a run from the affordance service (the store's owner) and write it to CSV or,
    for a ``.parquet`` name, Parquet (with the pose series)."""
    client = Client(session, config.robot)
    parquet = str(output).endswith(".parquet")
    try:
        run, layout, items = iter_run(client.affordance, run, samples=parquet)
        if parquet:
            n = write_parquet(run, layout, items, output)
        else:
            n = write_csv(layout, items, output)
    except RpcError as exc:
        print(f"afford export: {exc.message}", file=sys.stderr)
        return 1
    print(f"exported {n} interactions of run {run} to {output}")
    return 0
