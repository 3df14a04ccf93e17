"""The experience store's five ops (begin_run, record, runs, keys, interactions): the
affordance service owns ``<data_dir>/experience.sqlite``; the collector records through
``record``, and every reader (the concept service, the report, ``afford export``) fetches
runs in chunks with ``interactions``; no other process opens the file."""

from __future__ import annotations

import threading
from pathlib import Path

from bus_schema import affordance as msg
from bus_schema.affordance import is_tools_run, is_uniform_run
from bus_schema.errors import BadRequest, NotFound, NotReady, RequestError
from services.affordance.store import ExperienceStore, StoreError, StoreFull, default_path
from services.common.experience import from_record, to_record
from services.common.node import Node


class StoreOps:
    """The store's handlers (one connection, one request at a time), and the reads the
    predictors' ops make of it (``interactions_of``: a reader of its own, no lock held)."""

    def __init__(self, node: Node):
        self.node = node
        self.store_path = default_path(Path(node.config.data_dir))
        self.store_lock = threading.Lock()
        self.store: ExperienceStore | None = None
        self.store_problem = ""
        try:
            self.store = ExperienceStore(self.store_path, getattr(node.config, "store_max_mb", 0.0))
        except StoreError as exc:  # serve anyway: every store op says what is wrong
            self.store_problem = str(exc)
            node.log.error("experience store refused: %s", exc)
        else:
            node.on_close(self.store.close)

    def handlers(self) -> dict:
        return {
            msg.BeginRun: self.handle_begin_run,
            msg.Record: self.handle_record,
            msg.Runs: self.handle_runs,
            msg.Keys: self.handle_keys,
            msg.Interactions: self.handle_interactions,
        }

    def _store(self) -> ExperienceStore:
        if self.store is None:
            raise RequestError(
                f"the experience store cannot be used: {self.store_problem}", code="storage"
            )
        return self.store

    def _run(self, store: ExperienceStore, run: str) -> str:
        """``run``, or the newest when empty; not_ready / not_found say what to do."""
        runs = store.runs()
        if not runs:
            raise NotReady(
                f"the experience store ({self.store_path}) has no runs: `afford collect` first"
            )
        if not run:
            hand = [r for r in runs if not is_tools_run(r) and not is_uniform_run(r)]
            run = hand[-1] if hand else runs[-1]  # a uniform run only when named
        if run not in runs:
            raise NotFound(f"no run {run!r}; runs: {runs}", field="run")
        return run

    def handle_begin_run(self, req: msg.BeginRun) -> msg.RunInfo:
        with self.store_lock:
            store = self._store()
            try:
                store.start_run(req.run, req.layout, req.config)
            except ValueError as exc:  # the run exists with another layout
                raise RequestError(str(exc), field="layout", code="conflict") from None
            except StoreFull as exc:
                raise RequestError(str(exc), code="storage") from None
            return msg.RunInfo(**store.info(req.run))

    def handle_record(self, req: msg.Record) -> msg.RecordReply:
        item = from_record(req.run, req.interaction)
        with self.store_lock:
            store = self._store()
            try:
                stored = store.record(item)  # looks the run's layout up: KeyError if none
            except KeyError:
                raise NotFound(f"no run {req.run!r}: begin_run first", field="run") from None
            except ValueError as exc:  # a feature vector of the wrong length
                raise BadRequest(str(exc), field="interaction") from None
            except StoreFull as exc:
                raise RequestError(str(exc), code="storage") from None
            return msg.RecordReply(stored=stored, count=store.count(req.run))

    def handle_runs(self, _: msg.Runs) -> msg.RunsReply:
        with self.store_lock:
            store = self._store()
            runs = [msg.RunInfo(**store.info(r)) for r in store.runs()]
        return msg.RunsReply(store=str(self.store_path), runs=runs)

    def handle_keys(self, req: msg.Keys) -> msg.KeysReply:
        with self.store_lock:
            store = self._store()
            run = self._run(store, req.run)
            done = sorted(store.done(run))
        return msg.KeysReply(run=run, keys=[k[1:] for k in done])

    def handle_interactions(self, req: msg.Interactions) -> msg.InteractionsReply:
        with self.store_lock:
            store = self._store()
            run = self._run(store, req.run)
            total = store.count(run)
            layout = store.layout(run)
            items = list(store.interactions(run, req.offset, req.limit, req.samples))
        end = req.offset + len(items)
        return msg.InteractionsReply(
            run=run,
            layout=layout,
            total=total,
            offset=req.offset,
            next=end if end < total else -1,
            items=[to_record(i) for i in items],
        )

    def interactions_of(self, run: str) -> tuple[str, list]:
        """``run`` (or the newest) and its interactions without their samples, read by a
        connection of its own (WAL: the store's requests go on meanwhile)."""
        self._store()  # refused at start: say why
        store = ExperienceStore(self.store_path)
        try:
            run = self._run(store, run)
            return run, list(store.interactions(run, samples=False))
        finally:
            store.close()
