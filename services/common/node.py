"""A service's life: config -> session -> ports -> liveliness -> wait for a signal -> close.

``run_service`` opens one client session, lets the service declare its ports on a ``Node``,
declares the liveliness token last (so a live token means the ports are up), waits until
SIGTERM or SIGINT, then undeclares everything in reverse order and closes the session,
each of the two steps bounded by ``close_timeout`` (an op still running in its handler does
not hold the stop: tests/integration/test_stop.py). A signal is a normal exit: the return
code is 0.
"""

from __future__ import annotations

import faulthandler
import logging
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

import zenoh

from bus_schema import keys
from bus_schema.header import Message
from bus_schema.registry import Port
from bus_schema.rpc import Request
from services import allocator
from services.common import instance, memory, stats
from services.common.bus import StreamPublisher, close_session, declare_alive, open_session
from services.common.config import ServiceConfig
from services.common.rpc import Handler, RpcServer


def setup_logging(service: str, level: str) -> logging.Logger:
    """Log to stderr with the service name on each line; returns ``afford.<service>``."""
    logging.basicConfig(
        stream=sys.stderr,
        level=getattr(logging, level.upper(), logging.INFO),
        format=f"%(asctime)s %(levelname)s {service} %(name)s: %(message)s",
    )
    return logging.getLogger(f"afford.{service}")


class Node:
    """A service's handle on the bus: its config, its session, and port declarations.

    Everything declared through the node is undeclared in reverse order by ``close``.
    ``stop`` is set when the service is asked to stop; loops in threads watch it.
    """

    def __init__(self, service: str, config: ServiceConfig, session: zenoh.Session):
        self.service = service
        self.config = config
        self.session = session
        self.log = logging.getLogger(f"afford.{service}")
        self.stop = threading.Event()
        self._closers: list[Callable[[], None]] = []

    @property
    def source(self) -> str:
        """``service/instance``: the header source of this node's publications."""
        return f"{self.service}/{self.config.instance_name}"

    def key(self, port: str) -> str:
        """Key of one of this service's own ports, with its robot and instance."""
        return keys.service_key(self.service, port, self.config.robot, self.config.instance)

    def rpc(
        self,
        port: Port,
        handlers: Mapping[type[Request], Handler],
        errors: Mapping[type[Exception], str] | None = None,
        key: str | None = None,
    ) -> RpcServer:
        server = RpcServer(
            self.session,
            key or self.key("rpc"),
            port,
            handlers,
            service=self.service,
            instance=self.config.instance_name,
            errors=errors,
            workers=self.config.rpc_workers,
        )
        self.on_close(server.undeclare)
        return server

    def publisher(
        self, key: str, message_type: type[Message], congestion: str = "block"
    ) -> StreamPublisher:
        pub = StreamPublisher(self.session, key, message_type, self.source, congestion)
        self.on_close(pub.undeclare)
        return pub

    def guarded(self, key: str, callback: Callable[[zenoh.Sample], Any]):
        """``callback`` wrapped so that it can never raise into Zenoh's thread (logged), and
        its samples counted for ``stats``."""

        def safe(sample: zenoh.Sample) -> None:
            try:
                stats.received(str(sample.key_expr), sample.payload.to_bytes())
                callback(sample)
            except Exception:
                self.log.exception("%s: subscriber callback failed", key)

        return safe

    def subscriber(self, key: str, callback: Callable[[zenoh.Sample], Any]):
        """Subscribe with a guarded callback, undeclared when the service stops."""
        sub = self.session.declare_subscriber(key, self.guarded(key, callback))
        self.on_close(sub.undeclare)
        return sub

    def queryable(self, key: str, answer: Callable[[], bytes]):
        """Serve state that late joiners need (intrinsics, a transform) on ``key``."""

        def on_query(query: zenoh.Query) -> None:
            try:
                query.reply(key, answer())
            except Exception:
                self.log.exception("%s: queryable failed", key)
            finally:
                query.drop()

        queryable = self.session.declare_queryable(key, on_query, complete=True)
        self.on_close(queryable.undeclare)
        return queryable

    def on_close(self, closer: Callable[[], None]) -> None:
        """Run ``closer`` when the node closes (in reverse order of registration)."""
        self._closers.append(closer)

    def close(self) -> None:
        self.stop.set()
        while self._closers:
            closer = self._closers.pop()
            try:
                closer()
            except Exception:
                self.log.exception("error while undeclaring")


def bounded(step: Callable[[], Any], timeout: float, what: str, log: logging.Logger) -> bool:
    """Run ``step`` in a helper thread; give up after ``timeout`` seconds (True: done)."""
    done = threading.Event()

    def run() -> None:
        try:
            step()
        finally:
            done.set()

    threading.Thread(target=run, name=f"stop: {what}", daemon=True).start()
    if not done.wait(timeout):
        log.warning("%s took over %.1f s (an op still running?); exiting anyway", what, timeout)
        return False
    return True


def stop_event() -> threading.Event:
    """The process's stop request: ``services.STOP`` (set from the process's first line of
    Python when it was started as ``python -m services.<name>``), its handlers installed
    here too for a service started another way (``python -m tests.echo_service``); none
    off the main thread, which alone may take signals."""
    import services

    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGTERM, signal.SIGINT):
            signal.signal(sig, lambda *_: services.STOP.set())
    return services.STOP


def watch_the_stop(config: ServiceConfig, log: logging.Logger) -> float:
    """Arm a dump of every thread's stack for a stop that outlives its bound (undeclaring
    and closing, each within ``close_timeout``, and half a second more): written to stderr
    by faulthandler's own thread, so it comes even while a C call holds the interpreter.
    Returns the bound (s)."""
    bound = 2 * config.close_timeout + 0.5
    log.info("stopping (within %.1f s; past that, every thread's stack is dumped)", bound)
    faulthandler.dump_traceback_later(bound, exit=False)
    return bound


def run_service(
    service: str,
    config: ServiceConfig,
    build: Callable[[Node], Any],
    open_bus: Callable[[], zenoh.Session] | None = None,
) -> int:
    """Run a service until SIGTERM/SIGINT; return its exit code (0 on a clean stop).

    build(node) declares the service's ports. ``open_bus``, when given, opens the session
    instead of a client session to ``config.router`` (the router opens a router-mode one).
    A stop requested while the process starts (``services.STOP``: from its first line of
    Python) is a clean exit: before the session opens, nothing is opened; after, what was
    declared is undeclared and no liveliness token is declared.
    """
    log = setup_logging(service, config.log_level)
    stop = stop_event()
    if stop.is_set():
        log.info("stopped while starting (nothing declared)")
        return 0
    if service in memory.FRAME_SERVICES:
        _frame_allocator(log)
    if open_bus is None:
        log.info("connecting to router %s", config.router)
        session = open_session(config.router, attempts=20)
    else:
        session = open_bus()
    config, claim = instance.resolve(session, service, config)
    node = Node(service, config, session)
    if claim is not None:
        node.on_close(claim.undeclare)
    closed_in_time = True
    try:
        build(node)
        if not stop.is_set():
            _serve(node, service, config, log, stop)
    finally:
        watch_the_stop(config, log)
        # each step bounded: undeclaring a port waits for its callbacks in flight, and an
        # op that runs for minutes (an act, a placements set computed, a learn) must not
        # hold the stop past its timeout (the process exits; the caller gets no reply)
        closed_in_time = bounded(node.close, config.close_timeout, "undeclaring the ports", log)
        closed_in_time = close_session(session, config.close_timeout) and closed_in_time
    log.info("stopped")
    if not closed_in_time:
        logging.shutdown()
        os._exit(0)  # Zenoh's own threads may still hold the interpreter open
    faulthandler.cancel_dump_traceback_later()
    return 0


def _frame_allocator(log: logging.Logger) -> None:
    """Say which allocator this frame service runs under; glibc's tuned where it is glibc's
    (services/allocator.py, services/common/memory.py)."""
    name = memory.allocator()
    if name == "jemalloc":
        log.info("allocator: jemalloc (%s)", os.environ.get("MALLOC_CONF", "its defaults"))
        return
    tuned = memory.tune()  # before the first frame
    if os.environ.get(allocator.ALLOCATOR_ENV) == "jemalloc":
        log.warning(
            "allocator: %s, though %s=jemalloc: no libjemalloc installed (apt-get install "
            "libjemalloc2)",
            name,
            allocator.ALLOCATOR_ENV,
        )
    else:
        log.info("allocator: %s%s", name, " (tuned: services/common/memory.py)" if tuned else "")


def _serve(node: Node, service: str, config, log: logging.Logger, stop: threading.Event) -> None:
    """Declare the liveliness token and wait for the stop, trimming the heap now and then."""
    # after the build: loading a model traced took minutes; growth is what is traced
    memory.start_tracing(service, config.data_dir)  # only if AFFORD_TRACE_MEMORY names it
    token = declare_alive(node.session, service, config.instance, config.robot)
    node.on_close(token.undeclare)
    log.info("up: %s", keys.alive(service, config.instance, config.robot))
    next_trim = time.monotonic() + memory.TRIM_EVERY
    while not stop.is_set():
        stop.wait(0.5)  # a timeout keeps the main thread responsive to signals
        if time.monotonic() > next_trim:  # freed pages back to the kernel (long runs)
            memory.trim()
            next_trim = time.monotonic() + memory.TRIM_EVERY
    log.info("stopping")
