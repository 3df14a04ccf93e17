"""The data-collection routine of thesis 3.2 over any number of workers.

A worker is one simulator instance with its own Kinect, calibration and perception (found
by liveliness). For each planned (object, placement, behavior): reset the world (seeded),
spawn the object, settle, perceive it (snapshot: before), act, settle, perceive it again
(after), take the simulator's tutor label, and record the interaction with the affordance
service (the store's owner). Keys already stored are skipped, so an interrupted run resumes
where it stopped.
"""

from __future__ import annotations

import dataclasses
import queue
import threading
import time
from collections import Counter
from collections.abc import Callable

import numpy as np
import zenoh

from bus_schema import keys
from bus_schema.arrays import decode_array
from bus_schema.errors import RpcError
from bus_schema.sim import BEHAVIORS, PlacementEntry
from core.experience import Interaction, TruePose, Truth
from core.matching import nearest
from core.tool_relations import PULL, PUSHES
from services.common.bus import alive_instances
from services.common.client import Client
from services.common.experience import to_record


@dataclasses.dataclass(frozen=True)
class Task:
    object: str
    placement: int
    x: float
    y: float
    yaw: float
    behavior: str
    seed: int
    tool: str = ""  # a tool push: the catalogue object held to push with


#: Where the tool stands while the robot looks (m, robot frame: x, y, yaw): at the table's
#: right edge, clear of every placement and of where a push right can take an object
#: (pushes stop 10 cm from the edge: y <= 0.30).
TOOL_SPOT = (-0.20, 0.36, 0.0)
#: Where a hook (16 cm across: it would not fit at the edge) lies while the robot looks: at
#: the table's side away from the object (``hook_spot``), its bar on the table.
HOOK_Y = 0.32


def hook_spot(y: float) -> tuple[float, float, float]:
    """Where a hook lies (x, y, yaw) while the robot looks at an object at ``y``: the
    other side of the table."""
    return (TOOL_SPOT[0], -HOOK_Y if y >= 0 else HOOK_Y, 0.0)


@dataclasses.dataclass
class CollectionProgress:
    total: int
    done: int = 0
    skipped: int = 0
    failed: int = 0  # attempts that failed with an error and were tried again
    unseen: int = 0  # interactions whose object perception did not see before acting
    abandoned: list = dataclasses.field(default_factory=list)  # tasks that failed every try
    labels: Counter = dataclasses.field(default_factory=Counter)
    started: float = dataclasses.field(default_factory=time.monotonic)
    calls: dict = dataclasses.field(default_factory=dict)  # op -> seconds of each call

    def observe(self, op: str, seconds: float, error: str | None) -> None:
        """The client's observer: every RPC the collection makes, timed."""
        self.calls.setdefault(op, []).append(seconds)

    def latency(self) -> dict[str, dict[str, float]]:
        """Per op (``sim.act``, ``perception.snapshot``, ...): calls, their total seconds
        and p50/p99/max in ms."""
        out = {}
        for op, times in sorted(self.calls.items()):
            ms = 1e3 * np.asarray(times)
            out[op] = {
                "n": len(ms),
                "seconds": float(ms.sum() / 1e3),
                "p50": float(np.percentile(ms, 50)),
                "p99": float(np.percentile(ms, 99)),
                "max": float(ms.max()),
            }
        return out

    @property
    def rate(self) -> float:
        """Interactions per second since the start (this process's own)."""
        elapsed = time.monotonic() - self.started
        return (self.done - self.skipped) / elapsed if elapsed > 0 else 0.0

    @property
    def eta(self) -> float:
        """Seconds left at the current rate; -1 while the rate is unknown."""
        return (self.total - self.done) / self.rate if self.rate > 0 else -1.0

    def summary(self) -> str:
        """Rate, time left and label counts (what a progress bar shows beside the count)."""
        eta = f"{self.eta:.0f} s" if self.eta >= 0 else "? s"
        labels = " ".join(f"{k}:{v}" for k, v in sorted(self.labels.items()))
        return f"{self.rate:.1f}/s, ETA {eta}, {labels}"


def plan(placements: list[PlacementEntry], seed: int) -> list[Task]:
    """Every placement x every behavior, each with its own seed derived from ``seed``."""
    tasks = []
    for i, p in enumerate(placements):
        for j, behavior in enumerate(BEHAVIORS):
            tasks.append(
                Task(
                    p.name,
                    p.index,
                    p.x,
                    p.y,
                    p.yaw,
                    behavior,
                    seed * 100_003 + i * len(BEHAVIORS) + j,
                )
            )
    return tasks


def plan_tools(
    placements: list[PlacementEntry], tools: list[str], seed: int, hooks: list[str] = ()
) -> list[Task]:
    """Every placement x every tool push, the tools taken in turn (placement i, push j:
    tool ``(i * 3 + j) mod len(tools)``), then every placement x a pull with a hook
    (``hooks`` in turn), each task with its own seed."""
    if not tools and not hooks:
        raise ValueError("plan_tools needs at least one tool or hook")
    tasks = []
    n = len(PUSHES)
    for i, p in enumerate(placements if tools else []):
        for j, behavior in enumerate(PUSHES):
            tasks.append(
                Task(
                    p.name, p.index, p.x, p.y, p.yaw, behavior,
                    seed * 100_003 + i * n + j, tools[(i * n + j) % len(tools)],
                )
            )  # fmt: skip
    base = len(placements) * n
    for i, p in enumerate(placements if hooks else []):
        hook = hooks[i % len(hooks)]
        tasks.append(Task(p.name, p.index, p.x, p.y, p.yaw, PULL, seed * 100_003 + base + i, hook))
    return tasks


def workers(session: zenoh.Session, robot: str = keys.ROBOT) -> list[str | None]:
    """Instances that have a simulator and a perception service alive (None = unscaled)."""
    alive = alive_instances(session, robot)
    sims = {i for s, i in alive if s == "simulator"}
    percs = {i for s, i in alive if s == "perception"}
    return [None if i == keys.MAIN else i for i in sorted(sims & percs)]


class Worker:
    """Runs tasks on one instance (its simulator, perception and calibration)."""

    def __init__(self, client: Client, instance: str | None, frames: int):
        self.bus = client.of(instance)
        self.frames = frames

    def calibrate(self) -> float:
        """Calibrate the worker's Kinect on a cleared table (a reset parks the arms): what
        the last interaction of another run left there can hide the markers."""
        self.bus.sim.reset(seed=0)
        return self.bus.calibration.calibrate(timeout=180).rms

    def place(self, name: str, x: float, y: float, yaw: float, seed: int):
        """A fresh world (seeded) with the object alone on the table, settled; perception's
        tracks reset. Returns the simulator's object and the sim time it settled at."""
        sim = self.bus.sim
        sim.reset(seed=seed)
        self.bus.perception.reset_tracks()
        spawned = sim.spawn(name=name, x=x, y=y, yaw=yaw).object
        return spawned, sim.settle(max_time=2.0).sim_time

    def perceive(
        self, sim_time: float, near: tuple[float, float], track: int | None, seed: int = -1
    ):
        """What perception sees of the object in a snapshot at ``sim_time`` or later: the
        tracked object ``track``, or the seen object nearest ``near``; None when none is.
        ``seed`` >= 0: a seeded (repeatable) snapshot."""
        snap = self.bus.perception.snapshot(
            frames=self.frames, min_sim_time=sim_time, seed=seed, timeout=120
        )
        if track is not None:  # the same object after the behavior; None if it is gone
            return next((o for o in snap.objects if o.id == track), None)
        present = [o for o in snap.objects if o.presence > 0]
        return nearest(present, near, within=None)

    def run_tool(self, task: Task, run: str, size: int) -> Interaction:
        """One tool push: the object at its placement and the tool at ``TOOL_SPOT`` (a hook
        at ``hook_spot``), both
        perceived in one snapshot, the push, the object perceived again. The features are
        the object's followed by the tool's (both as perception saw them before the push);
        an interaction where either was not seen is stored with zero features and
        ``truth.unseen`` set, as the hand's are."""
        sim, half = self.bus.sim, size // 2
        spawned, _ = self.place(task.object, task.x, task.y, task.yaw, task.seed)
        spot = hook_spot(task.y) if task.behavior == PULL else TOOL_SPOT
        tool = sim.spawn(name=task.tool, x=spot[0], y=spot[1], yaw=spot[2]).object
        t0 = sim.settle(max_time=2.0).sim_time
        before = held = None
        for _ in range(2):  # not seen: look once more before giving up on this one
            snap = self.bus.perception.snapshot(frames=self.frames, min_sim_time=t0, timeout=120)
            present = [o for o in snap.objects if o.presence > 0]
            before = nearest(present, (task.x, task.y))
            held = nearest([o for o in present if o is not before], spot[:2])
            if before is not None and held is not None:
                break
        act = sim.tool_act(behavior=task.behavior, object=spawned.id, tool=tool.id, timeout=120)
        t1 = sim.settle(max_time=2.0).sim_time
        seen = before is not None and held is not None
        after = self.perceive(t1, (task.x, task.y), before.id) if seen else None
        zeros = np.zeros(half)
        held_features = np.array(held.features) if seen else zeros
        return _interaction(
            task, run, act, spawned,
            np.concatenate([np.array(before.features) if seen else zeros, held_features]),
            np.concatenate([zeros if after is None else np.array(after.features), held_features]),
            unseen=not seen, hand=act.hand, tool=task.tool,
        )  # fmt: skip

    def run(self, task: Task, run: str, size: int) -> Interaction:
        """One interaction (a tool push: ``run_tool``). When perception does not see the
        object before the behavior (twice), the interaction is still carried out and
        stored, its features all zero and ``truth.unseen`` set, so the run stays
        complete; learners leave it out."""
        if task.tool:
            return self.run_tool(task, run, size)
        sim = self.bus.sim
        spawned, t0 = self.place(task.object, task.x, task.y, task.yaw, task.seed)
        before = self.perceive(t0, (task.x, task.y), None)
        if before is None:  # not seen: look once more before giving up on this one
            before = self.perceive(t0, (task.x, task.y), None)
        act = sim.act(behavior=task.behavior, object=spawned.id, timeout=120)
        t1 = sim.settle(max_time=2.0).sim_time
        after = None
        if before is not None:
            after = self.perceive(t1, (task.x, task.y), before.id)
        zeros = np.zeros(size)
        return _interaction(
            task, run, act, spawned,
            zeros if before is None else np.array(before.features),
            zeros if after is None else np.array(after.features),
            unseen=before is None,
        )  # fmt: skip


def _interaction(task: Task, run: str, act, spawned, before, after, unseen: bool, **more):
    """The stored interaction of a task: the features perception saw before and after,
    the simulator's label, and what only the simulator knows (``truth``: the true poses,
    the plan's flags and reason, the noun and adjectives, whether perception missed it,
    and ``more``), which no learner reads; the pose series of the behavior."""
    truth = Truth(
        before=TruePose(pos=act.before.pos, orn=act.before.orn),
        after=TruePose(pos=act.after.pos, orn=act.after.orn),
        reached=act.reached,
        touched=act.touched,
        reason=act.reason,
        adjectives=dict(spawned.adjectives),
        noun=spawned.noun,
        unseen=unseen,
        engine=act.engine,
        **more,
    )
    samples = decode_array(act.samples, "samples", dtype="float64", shape=(None, 8))
    return Interaction(
        run=run,
        object=task.object,
        placement=task.placement,
        behavior=task.behavior,
        seed=task.seed,
        label=act.effect,
        before=before,
        after=after,
        truth=truth,
        samples=np.array(samples),
    )


def collect(
    client: Client,
    run: str,
    tasks: list[Task],
    instances: list[str | None],
    *,
    frames: int = 1,
    on_progress: Callable[[CollectionProgress], None] | None = None,
    patience: float = 120.0,
    max_attempts: int = 5,
) -> CollectionProgress:
    """Run the tasks not yet stored over the instances in parallel, recording each
    interaction through the affordance service (which owns the store); returns the progress.

    A task whose worker fails (a service restarting, a timeout) goes back in the queue and
    that worker backs off (0.5 s doubling to 8 s); the run gives up, raising RuntimeError,
    only when no worker has stored anything for ``patience`` seconds, or at once when the
    store cannot keep what it is given (``storage``: a full disk). A task that fails
    ``max_attempts`` times is abandoned (listed in ``progress.abandoned``, not stored). What
    was stored stays stored: the same call again resumes."""
    progress = CollectionProgress(total=len(tasks))
    client = client.observed(progress.observe)  # every call of the collection timed
    affordance = client.affordance  # the store's owner
    done = {tuple(k) for k in affordance.keys(run=run, timeout=60).keys}
    size = next(r.features for r in affordance.runs().runs if r.run == run)
    todo: queue.Queue = queue.Queue()
    for task in tasks:
        if (task.object, task.placement, task.behavior, task.seed) in done:
            progress.done += 1
            progress.skipped += 1
        else:
            todo.put(task)
    work = _Collection(client, run, size, frames, todo, progress, on_progress,
                       patience, max_attempts)  # fmt: skip
    threads = [threading.Thread(target=work.loop, args=(i,), daemon=True) for i in instances]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    if work.full:
        raise RuntimeError(f"the store stopped the collection: {work.full[0].message}")
    if not todo.empty():
        raise RuntimeError(
            f"collection stopped with {todo.qsize()} tasks left, nothing stored for "
            f"{patience:.0f} s: {work.errors[-1]}"
        )
    return progress


class _Collection:
    """What the workers' threads of one ``collect`` share: the queue, the progress, the
    errors and attempts, the time of the last interaction stored."""

    def __init__(self, client, run, size, frames, todo, progress, on_progress, patience,
                 max_attempts):  # fmt: skip
        self.client, self.run, self.size, self.frames = client, run, size, frames
        self.todo, self.progress, self.on_progress = todo, progress, on_progress
        self.patience, self.max_attempts = patience, max_attempts
        self.lock = threading.Lock()
        self.errors: list[BaseException] = []
        self.attempts: Counter = Counter()
        self.last_success = time.monotonic()
        self.full: list[RpcError] = []  # the store refused to keep more: every worker stops

    def loop(self, instance: str | None) -> None:
        worker = Worker(self.client, instance, self.frames)
        failures = 0  # in a row, on this worker
        while not self.full:
            try:
                task = self.todo.get_nowait()
            except queue.Empty:
                return
            try:
                item = worker.run(task, self.run, self.size)
                self.client.affordance.record(run=self.run, interaction=to_record(item), timeout=60)
            except RpcError as exc:  # the worker's or the store's service is down or restarting
                if exc.code == "storage":
                    self.full.append(exc)
                    return
                if self._failed(task, exc) > self.patience:
                    return
                failures += 1
                time.sleep(min(8.0, 0.5 * 2 ** (failures - 1)))
                continue
            failures = 0
            self._stored(item)

    def _failed(self, task: Task, exc: RpcError) -> float:
        """Count a failure and put the task back (or abandon it after ``max_attempts``);
        the seconds since anything was stored."""
        with self.lock:
            self.progress.failed += 1
            self.errors.append(exc)
            self.attempts[task] += 1
            if self.attempts[task] < self.max_attempts:
                self.todo.put(task)  # another worker (or this one, later) tries again
            else:
                self.progress.abandoned.append(
                    f"{task.object}/{task.placement}/{task.behavior}: {exc}"
                )
            return time.monotonic() - self.last_success

    def _stored(self, item: Interaction) -> None:
        with self.lock:
            self.last_success = time.monotonic()
            self.progress.labels[item.label] += 1
            self.progress.unseen += item.truth.unseen
            self.progress.done += 1
            if self.on_progress is not None:
                self.on_progress(self.progress)
