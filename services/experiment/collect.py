"""The data-collection routine of thesis 3.2 over any number of workers.

A worker is one simulator instance with its own Kinect, calibration and perception (found
by liveliness). For each planned (object, placement, behavior): reset the world (seeded),
spawn the object, settle, perceive it (snapshot: before), act, settle, perceive it again
(after), take the simulator's tutor label, and store the interaction. Keys already in the
store are skipped, so an interrupted run resumes where it stopped.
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
from bus_schema.errors import RpcError
from bus_schema.sim import BEHAVIORS
from services.affordance.store import ExperienceStore, Interaction
from services.common.bus import alive_instances
from services.common.client import call


@dataclasses.dataclass(frozen=True)
class Task:
    object: str
    placement: int
    x: float
    y: float
    yaw: float
    behavior: str
    seed: int


@dataclasses.dataclass
class Progress:
    total: int
    done: int = 0
    skipped: int = 0
    failed: int = 0
    labels: Counter = dataclasses.field(default_factory=Counter)
    started: float = dataclasses.field(default_factory=time.monotonic)

    @property
    def rate(self) -> float:
        """Interactions per second since the start (this process's own)."""
        elapsed = time.monotonic() - self.started
        return (self.done - self.skipped) / elapsed if elapsed > 0 else 0.0

    def line(self) -> str:
        left = self.total - self.done
        eta = left / self.rate if self.rate > 0 else float("inf")
        eta_text = f"{eta:5.0f} s" if np.isfinite(eta) else "    ? s"
        width = 30
        filled = int(width * self.done / max(1, self.total))
        labels = " ".join(f"{k}:{v}" for k, v in sorted(self.labels.items()))
        return (
            f"[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} "
            f"{self.rate:4.1f}/s ETA {eta_text} {labels}"
        )


def plan(placements: list[dict], seed: int) -> list[Task]:
    """Every placement x every behavior, each with its own seed derived from ``seed``."""
    tasks = []
    for i, p in enumerate(placements):
        for j, behavior in enumerate(BEHAVIORS):
            tasks.append(
                Task(
                    p["name"],
                    p["index"],
                    p["x"],
                    p["y"],
                    p["yaw"],
                    behavior,
                    seed * 100_003 + i * len(BEHAVIORS) + j,
                )
            )
    return tasks


def workers(session: zenoh.Session, robot: str = keys.ROBOT) -> list[str | None]:
    """Instances that have a simulator and a perception service alive (None = unscaled)."""
    alive = alive_instances(session, robot)
    sims = {i for s, i in alive if s == "simulator"}
    percs = {i for s, i in alive if s == "perception"}
    return [None if i == keys.MAIN else i for i in sorted(sims & percs)]


class Worker:
    """Runs tasks on one instance."""

    def __init__(self, session: zenoh.Session, instance: str | None, robot: str, frames: int):
        self.session = session
        self.sim = keys.sim_rpc(robot, instance)
        self.perception = keys.perception_rpc(robot, instance)
        self.calibration = keys.calibration_rpc(robot, instance)
        self.frames = frames

    def calibrate(self) -> float:
        return call(self.session, self.calibration, {"op": "calibrate"}, timeout=180)["rms"]

    def _object_features(self, sim_time: float, near: tuple[float, float], track: int | None):
        snap = call(
            self.session,
            self.perception,
            {"op": "snapshot", "frames": self.frames, "min_sim_time": sim_time},
            timeout=120,
        )
        objects = snap["objects"]
        if track is not None:  # the same object after the behavior; None if it is gone
            return next((o for o in objects if o["id"] == track), None)
        present = [o for o in objects if o["presence"] > 0]
        if not present:
            return None
        return min(present, key=lambda o: np.hypot(o["box"][0] - near[0], o["box"][1] - near[1]))

    def run(self, task: Task, run: str) -> Interaction | None:
        """One interaction; None when perception did not see the object at all before."""
        call(self.session, self.sim, {"op": "reset", "seed": task.seed})
        call(self.session, self.perception, {"op": "reset_tracks"})
        spawned = call(
            self.session,
            self.sim,
            {"op": "spawn", "name": task.object, "x": task.x, "y": task.y, "yaw": task.yaw},
        )["object"]
        t0 = call(self.session, self.sim, {"op": "settle", "max_time": 2.0})["sim_time"]
        before = self._object_features(t0, (task.x, task.y), None)
        if before is None:  # not seen: look once more before giving up on this one
            before = self._object_features(t0, (task.x, task.y), None)
        if before is None:
            return None
        act = call(
            self.session,
            self.sim,
            {"op": "act", "behavior": task.behavior, "object": spawned["id"]},
            timeout=120,
        )
        t1 = call(self.session, self.sim, {"op": "settle", "max_time": 2.0})["sim_time"]
        after = self._object_features(t1, (task.x, task.y), before["id"])
        after_features = np.zeros(len(before["features"])) if after is None else after["features"]
        samples = act["samples"]
        truth = {
            "before": act["before"],
            "after": act["after"],
            "reached": act["reached"],
            "touched": act["touched"],
            "reason": act["reason"],
            "adjectives": spawned["adjectives"],
            "noun": spawned["noun"],
        }
        return Interaction(
            run=run,
            object=task.object,
            placement=task.placement,
            behavior=task.behavior,
            seed=task.seed,
            label=act["effect"],
            before=np.array(before["features"]),
            after=np.array(after_features),
            truth=truth,
            samples=np.frombuffer(samples["data"], "<f8").reshape(samples["shape"]),
        )


def collect(
    session: zenoh.Session,
    store: ExperienceStore,
    run: str,
    tasks: list[Task],
    instances: list[str | None],
    *,
    robot: str = keys.ROBOT,
    frames: int = 2,
    on_progress: Callable[[Progress], None] | None = None,
) -> Progress:
    """Run the tasks not yet stored over the instances in parallel; returns the progress."""
    done = store.done(run)
    progress = Progress(total=len(tasks))
    todo: queue.Queue = queue.Queue()
    for task in tasks:
        if (run, task.object, task.placement, task.behavior, task.seed) in done:
            progress.done += 1
            progress.skipped += 1
        else:
            todo.put(task)
    lock = threading.Lock()
    errors: list[BaseException] = []

    def loop(instance: str | None) -> None:
        worker = Worker(session, instance, robot, frames)
        while True:
            try:
                task = todo.get_nowait()
            except queue.Empty:
                return
            try:
                item = worker.run(task, run)
            except RpcError as exc:
                with lock:
                    progress.failed += 1
                    errors.append(exc)
                todo.put(task)  # another worker (or this one) tries again
                if len(errors) > 3 * max(1, len(instances)) + 10:
                    return
                time.sleep(0.5)
                continue
            with lock:
                if item is not None:
                    store.record(item)
                    progress.labels[item.label] += 1
                else:
                    progress.failed += 1
                progress.done += 1
                if on_progress is not None:
                    on_progress(progress)

    threads = [threading.Thread(target=loop, args=(i,), daemon=True) for i in instances]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    if not todo.empty():
        raise RuntimeError(f"collection stopped with {todo.qsize()} tasks left: {errors[-1]}")
    return progress
