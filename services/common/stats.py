"""Process-wide traffic counters, answered by every RPC port's ``stats`` op (``afford top``).

Publishers count what they send, guarded subscribers what they receive and what the
header sequence numbers say was lost on the way, RPC servers their requests and the time
spent answering. Named stages (``stage``) add up the wall time of each part of the work:
the RPC server times every op as ``rpc:<op>``, services time their inner steps (the
Kinect's render and noise, perception's detection). One set per process: a service is
one process.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

import psutil

from bus_schema.header import SeqTracker, peek_header
from bus_schema.rpc import StageTime, StatsReply
from services.common import memory

_STARTED = time.monotonic()
_lock = threading.Lock()
_published: dict[str, int] = {}
_received: dict[str, int] = {}
_trackers: dict[str, SeqTracker] = {}
_rpc = {"requests": 0, "failures": 0, "seconds": 0.0, "max_ms": 0.0}
_stages: dict[str, list] = {}  # name -> [count, seconds]


def published(key: str) -> None:
    with _lock:
        _published[key] = _published.get(key, 0) + 1


def received(key: str, payload: bytes) -> None:
    """Count one sample on ``key``; if it carries a header, track its sequence number."""
    header = peek_header(payload)
    with _lock:
        _received[key] = _received.get(key, 0) + 1
        if header is not None:
            _trackers.setdefault(key, SeqTracker()).update(header.source, header.seq)


def answered(seconds: float, failed: bool) -> None:
    with _lock:
        _rpc["requests"] += 1
        _rpc["failures"] += failed
        _rpc["seconds"] += seconds
        _rpc["max_ms"] = max(_rpc["max_ms"], 1e3 * seconds)


def add_stage(name: str, seconds: float) -> None:
    """Count one run of stage ``name`` that took ``seconds``."""
    with _lock:
        entry = _stages.setdefault(name, [0, 0.0])
        entry[0] += 1
        entry[1] += seconds


@contextmanager
def stage(name: str) -> Iterator[None]:
    """Time the block as one run of stage ``name`` (also when it raises)."""
    started = time.perf_counter()
    try:
        yield
    finally:
        add_stage(name, time.perf_counter() - started)


def snapshot(service: str, instance: str, trace: str = "") -> StatsReply:
    """The counters now; with ``trace``, a tracemalloc snapshot written first."""
    trace_file = memory.dump(service, instance, trace)
    heap_mb, heap_free_mb = memory.heap()
    process = psutil.Process(os.getpid())
    cpu = process.cpu_times()
    workers_cpu = cpu.children_user + cpu.children_system  # the ones that ended
    workers_rss = 0.0
    for child in process.children(recursive=True):
        try:
            times = child.cpu_times()
            workers_cpu += times.user + times.system
            workers_rss += child.memory_info().rss / 2**20
        except psutil.Error:  # a worker that ended between the listing and the look
            continue
    with _lock:
        return StatsReply(
            service=service,
            instance=instance,
            pid=os.getpid(),
            uptime=time.monotonic() - _STARTED,
            cpu_seconds=cpu.user + cpu.system,
            rss_mb=process.memory_info().rss / 2**20,
            threads=process.num_threads(),
            rpc_requests=int(_rpc["requests"]),
            rpc_failures=int(_rpc["failures"]),
            rpc_seconds=float(_rpc["seconds"]),
            rpc_max_ms=float(_rpc["max_ms"]),
            published=dict(_published),
            received=dict(_received),
            lost={key: tracker.lost for key, tracker in _trackers.items()},
            stages={k: StageTime(count=c, seconds=t) for k, (c, t) in _stages.items()},
            workers_cpu_seconds=workers_cpu,
            workers_rss_mb=workers_rss,
            heap_mb=heap_mb,
            heap_free_mb=heap_free_mb,
            traced_mb=memory.traced(),
            trace_file=trace_file,
        )
