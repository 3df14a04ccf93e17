"""The console's bus side: what the page shows, gathered from the bus, made ready to send.

Per worker that a page looks at, a ``Feed`` (``feed.py``) follows the Kinect's and
perception's streams and keeps the newest image with the boxes drawn. Beside the feeds:
the services alive (liveliness), the planner's and the experiment's progress streams, and
the language service's names for the table (its ``table`` op, asked every
``table_every`` s while a page looks and after every sentence). ``changed`` is called after
every update; the web side (``web.py``) sends each page the newest of everything.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable
from pathlib import Path

import zenoh

from bus_schema import keys
from bus_schema.codec import Codec
from bus_schema.errors import RpcError
from bus_schema.experiment import Progress
from bus_schema.planner import PlannerProgress
from services.common.client import Client
from services.common.node import Node
from services.console.feed import Feed
from services.console.overlay import Label

PLAN: Codec[PlannerProgress] = Codec(PlannerProgress)
COLLECT: Codec[Progress] = Codec(Progress)

#: the services a page expects, in the order it lists them (compose.yaml's)
SERVICES = ("router", "simulator", "kinect", "calibration", "perception", "affordance",
            "concept", "planner", "language")  # fmt: skip
#: s a sentence may take: an act, a plan of five steps with re-plans (the planner's bound)
ASK_TIMEOUT = 300.0


class Console:
    """The console's state on the bus; the web side reads it and asks through it."""

    def __init__(self, node: Node, fps: float = 15.0, table_every: float = 1.0):
        self.node = node
        self.fps = max(1.0, fps)
        self.table_every = table_every
        config = node.config
        self.worker = config.worker  # the one the language acts on (its AFFORD_WORKER)
        bus = Client(node.session, config.robot, self.worker)
        self.language, self.affordance = bus.language, bus.affordance
        self.feeds: dict[str | None, Feed] = {}
        self.lock = threading.Lock()
        self.alive: set[tuple[str, str]] = set()
        self.plan: deque[dict] = deque(maxlen=12)  # the planner's steps, newest last
        self.collect: dict | None = None
        self.table_note = ""
        self.version = 0  # bumped on every change of status (services, progress, names)
        self.frames_sent = 0
        self._listeners: list[Callable[[], None]] = []
        self._table_now = threading.Event()
        robot = config.robot
        node.subscriber(keys.planner_progress(robot), self._on_plan)
        node.subscriber(keys.experiment_progress(robot), self._on_collect)
        watch = node.session.liveliness().declare_subscriber(
            keys.alive_all(robot), self._on_token, history=True
        )
        node.on_close(watch.undeclare)
        node.on_close(self._close_feeds)
        threading.Thread(target=self._table_loop, name="console table", daemon=True).start()

    # --- listeners (the web side) ----------------------------------------------------------

    def listen(self, callback: Callable[[], None]) -> None:
        self._listeners.append(callback)

    def changed(self) -> None:
        for callback in list(self._listeners):
            callback()

    def _bump(self) -> None:
        with self.lock:
            self.version += 1
        self.changed()

    # --- feeds -----------------------------------------------------------------------------

    def feed(self, worker: str | None) -> Feed:
        with self.lock:
            if worker not in self.feeds:
                self.feeds[worker] = Feed(self, worker)
            return self.feeds[worker]

    def viewers(self) -> int:
        with self.lock:
            return sum(f.users for f in self.feeds.values())

    def _close_feeds(self) -> None:
        self._table_now.set()
        for feed in list(self.feeds.values()):
            feed.close()

    # --- bus inputs --------------------------------------------------------------------------

    def _on_token(self, sample: zenoh.Sample) -> None:
        _, service, instance = keys.parse_alive(str(sample.key_expr))
        with self.lock:
            if sample.kind == zenoh.SampleKind.PUT:
                self.alive.add((service, instance))
            else:
                self.alive.discard((service, instance))
        self._bump()

    def _on_plan(self, sample: zenoh.Sample) -> None:
        step = PLAN.decode(sample.payload.to_bytes())
        with self.lock:
            if self.plan and self.plan[-1]["request"] != step.request:
                self.plan.clear()  # a new plan: its steps alone
            self.plan.append({
                "request": step.request, "step": step.step, "behavior": step.behavior,
                "planned": step.planned, "observed": step.observed,
                "replanned": step.replanned, "done": step.done, "success": step.success,
                "reason": step.reason,
            })  # fmt: skip
        self._bump()

    def _on_collect(self, sample: zenoh.Sample) -> None:
        progress = COLLECT.decode(sample.payload.to_bytes())
        with self.lock:
            self.collect = {
                "run": progress.run, "done": progress.done, "total": progress.total,
                "failed": progress.failed, "unseen": progress.unseen,
                "rate": round(progress.rate, 2), "eta": round(progress.eta, 1),
                "labels": dict(progress.labels), "workers": list(progress.workers),
                "finished": progress.finished,
            }  # fmt: skip
        self._bump()

    # --- the language's names ------------------------------------------------------------------

    def _table_loop(self) -> None:
        while not self.node.stop.is_set():
            self._table_now.wait(self.table_every)
            self._table_now.clear()
            if self.node.stop.is_set():
                return
            if self.viewers() and ("language", "main") in self.alive:
                self.refresh_names()

    def refresh_names(self) -> None:
        """Ask the language for its names of the table; give them to the language's feed."""
        try:
            reply = self.language.table(timeout=30)
        except RpcError as exc:
            note = f"no names: {exc.message}"
            labels: list[Label] | None = None
        else:
            note = reply.note
            labels = [
                Label(
                    number=o.id, noun=o.noun if o.confidence > 0 else "",
                    confidence=o.confidence, certainty=o.certainty, adjectives=o.adjectives,
                    confidences=o.confidences, stale=o.stale, track=o.track, box=o.box,
                )
                for o in reply.objects
            ]  # fmt: skip
        if labels is not None:
            feed = self.feed(self.worker)
            with feed.lock:
                feed.labeller.update(labels)
            feed.set_boxes()
        if note != self.table_note:
            self.table_note = note
            self._bump()

    # --- what the page asks ------------------------------------------------------------------

    def ask(self, text: str) -> dict:
        """One sentence to the language service: its answer as the page shows it, with the
        round trip's time (ms). A failure of the bus comes back as ``status`` error with
        its code and message (never raised)."""
        started = time.perf_counter()
        try:
            reply = self.language.ask(text=text, timeout=ASK_TIMEOUT)
        except RpcError as exc:
            return {
                "status": "error", "code": exc.code, "answer": exc.message, "clauses": [],
                "took_ms": round(1e3 * (time.perf_counter() - started), 1),
            }  # fmt: skip
        took = round(1e3 * (time.perf_counter() - started), 1)
        self._table_now.set()  # the table may have changed: new names at once
        return {
            "status": reply.status,
            "answer": reply.answer,
            "clauses": [
                {"kind": c.kind, "status": c.status, "answer": c.answer} for c in reply.clauses
            ],  # fmt: skip
            "unknown": list(reply.unknown),
            "conversation": {"it": reply.conversation.it, "last": reply.conversation.last,
                        "waiting": reply.conversation.waiting},
            "suggestions": list(reply.suggestions),
            "took_ms": took,
        }  # fmt: skip

    def runs(self) -> dict:
        """The experience store's runs (name, interactions, created), or why not."""
        try:
            reply = self.affordance.runs(timeout=10)
        except RpcError as exc:
            return {"error": exc.code, "message": exc.message}
        return {
            "store": reply.store,
            "runs": [{"run": r.run, "count": r.count, "created": r.created} for r in reply.runs],
        }

    def status(self, report: Path | None) -> dict:
        """Services up, workers, the language's worker, progress, the names' note."""
        with self.lock:
            alive = sorted(self.alive)
            plan = list(self.plan)
            collect = self.collect
            version = self.version
        up = {service for service, _ in alive}
        return {
            "version": version,
            "services": [{"name": s, "up": s in up} for s in SERVICES],
            "instances": [f"{s}/{i}" for s, i in alive],
            "workers": sorted({i for s, i in alive if s == "kinect"}),
            "language_worker": self.worker or keys.MAIN,
            "plan": plan,
            "collect": collect,
            "note": self.table_note,
            "report": report is not None and (report / "index.html").exists(),
        }
