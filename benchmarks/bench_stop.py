"""Does every service stop cleanly on SIGTERM, under load, every time?

    python benchmarks/bench_stop.py [--stops 50] [--services simulator kinect ...]
                                    [--hogs 2] [--random 4.0] [--seed 0]

A router on a free loopback port; then per service, ``--stops`` times: start it (``python -m
services.<name>``), wait for its liveliness token, load it (a thread sending its RPC port
``ping`` and ``stats`` queries back to back; the simulator also a placements set being
computed, an op that runs for a minute), send SIGTERM, and time the exit. A stop is clean
when the process exits 0 within the suite's 5 s (its ``close_timeout`` is 2 s per step of
the stop: undeclaring, closing the session). Prints per service the clean stops of all and
the slowest stop, as ``name value unit`` lines. ``router`` (in the default list, last): a
router started on a fresh port each time, loaded through two client sessions (its own RPC
port's ``ping`` and ``stats`` back to back, and a 300 kB sample published to a subscriber
every 10 ms, a depth stream's size), then sent SIGTERM the same way. ``--random S``: each
SIGTERM at a seeded random moment of the first S s after the spawn instead, whatever the
process does then (importing, connecting, declaring, serving); a clean stop then also
leaves no liveliness token. ``--hogs N``: N busy-loop processes beside, a starved machine.
Prints the stop times' p50/p90/max, the exit codes, and each unclean stop's log end (its
thread dump when it outlived the bound, ``services.common.node.watch_the_stop``).
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import dataclasses
import multiprocessing
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from bus_schema import keys  # noqa: E402
from bus_schema.errors import RpcError  # noqa: E402
from services.common.bus import close_session, open_session  # noqa: E402
from services.common.client import Client  # noqa: E402
from tests.conftest import STOP_TIMEOUT, start_router, stop_router, wait_alive  # noqa: E402
from tests.procs import Proc, free_port  # noqa: E402

SERVICES = ("simulator", "kinect", "calibration", "perception", "affordance", "concept",
            "planner", "language", "console", "router")  # fmt: skip


def load(bus, port: str, stop: threading.Event) -> None:
    """``ping`` and ``stats`` on the RPC port ``port`` (``sim``, ``kinect``, ...) until
    ``stop``."""
    rpc = Client(bus).port(port)
    while not stop.is_set():
        for op in (rpc.ping, rpc.stats):
            with contextlib.suppress(RpcError):
                op(timeout=2)


def one_stop(router, bus, service: str, data: Path, moment: float | None = None) -> Stop:
    """One start and SIGTERM of ``service``: once it is up and loaded, or (``moment``) that
    many seconds after its spawn, whatever it is doing then (importing, connecting,
    declaring, serving)."""
    env = {**router.env, "AFFORD_DATA_DIR": str(data), "AFFORD_CONSOLE_LISTEN": "127.0.0.1:0"}
    proc = Proc.module(f"services.{service}", env)
    try:
        if moment is not None:  # a token left behind?
            return sigterm_at(proc, moment, lambda: wait_alive(bus, keys.alive(service), 0.5))
        if not wait_alive(bus, keys.alive(service), 60):
            raise RuntimeError(f"{service} did not come up\n{proc.report()}")
        stop = threading.Event()
        port = "sim" if service == "simulator" else service
        loaders = [threading.Thread(target=load, args=(bus, port, stop), daemon=True)]
        if service == "simulator":  # an op that runs for a minute, in its handler at the stop
            loaders.append(threading.Thread(target=_placements, args=(bus,), daemon=True))
        for t in loaders:
            t.start()
        time.sleep(0.5)  # the load flowing
        started = time.monotonic()
        code = proc.terminate(STOP_TIMEOUT)
        took = time.monotonic() - started
        stop.set()
        return Stop(code, took, None, False, "" if code == 0 else proc.text()[-3000:])
    finally:
        proc.terminate(1.0)
        proc.discard()


@dataclasses.dataclass
class Stop:
    """One stop: the exit code, how long it took (s), when it was sent (s after the spawn;
    None: once up and loaded), whether a liveliness token was left, the log's end when the
    exit was not 0 (a thread dump, when the stop outlived its bound)."""

    code: int
    took: float
    moment: float | None
    token_left: bool
    tail: str
    served: bool = True  # the stop came once the service was up (else: while starting)


def sigterm_at(proc: Proc, moment: float, token_left=lambda: False) -> Stop:
    """SIGTERM ``proc`` ``moment`` s after its spawn, whatever it does then, and time its
    exit; up by then when its log said so before it said it was stopping."""
    time.sleep(moment)
    started = time.monotonic()
    code = proc.terminate(STOP_TIMEOUT)
    took = time.monotonic() - started
    text = proc.text()
    served = "up: " in text.split("stopping")[0]
    return Stop(code, took, moment, token_left(), text[-3000:] if code else "", served)


def hog(stop) -> None:
    """A CPU hog: a busy loop in its own process until ``stop`` is set."""
    while not stop.is_set():
        sum(i * i for i in range(10_000))


def stream(session, stop: threading.Event) -> None:
    """A depth frame's worth of bytes published every 10 ms (a subscriber takes them)."""
    pub = session.declare_publisher("bench/stop/frames")
    payload = bytes(300_000)
    while not stop.wait(0.01):
        pub.put(payload)


def router_stop(moment: float | None = None) -> Stop:
    """A router's stop: loaded once up, or (``moment``) that many seconds after its spawn."""
    if moment is not None:
        endpoint = f"tcp/127.0.0.1:{free_port()}"
        proc = Proc.module(
            "services.router", {"AFFORD_ROUTER_LISTEN": endpoint, "AFFORD_ROUTER": endpoint}
        )
        try:
            return sigterm_at(proc, moment)
        finally:
            proc.terminate(1.0)
            proc.discard()
    router = start_router()
    a, b = open_session(router.endpoint), open_session(router.endpoint)
    b.declare_subscriber("bench/stop/frames", lambda _: None)
    stop = threading.Event()
    loaders = [
        threading.Thread(target=load, args=(a, "router", stop), daemon=True),
        threading.Thread(target=stream, args=(a, stop), daemon=True),
    ]
    try:
        for t in loaders:
            t.start()
        time.sleep(0.5)  # the load flowing
        started = time.monotonic()
        code = stop_router(router)
        tail = "" if code == 0 else router.proc.text()[-3000:]
        return Stop(code, time.monotonic() - started, moment, False, tail)
    finally:
        stop.set()
        for t in loaders:
            t.join(5.0)
        close_session(a, 2.0)
        close_session(b, 2.0)
        router.proc.terminate(1.0)
        router.proc.discard()


def _placements(bus) -> None:
    with contextlib.suppress(RpcError):
        Client(bus).sim.placements(seed=9, total=60, timeout=120)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stops", type=int, default=50)
    parser.add_argument("--services", nargs="+", default=list(SERVICES))
    parser.add_argument("--hogs", type=int, default=0, help="CPU hogs beside (processes)")
    parser.add_argument(
        "--random", type=float, default=0.0, metavar="S",
        help="SIGTERM at a uniform random moment of the first S s after the spawn (seeded)",
    )  # fmt: skip
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    data = Path(tempfile.mkdtemp(prefix="bench-stop-"))
    quit_hogs = multiprocessing.get_context("spawn").Event()
    hogs = [multiprocessing.get_context("spawn").Process(target=hog, args=(quit_hogs,))
            for _ in range(args.hogs)]  # fmt: skip
    for h in hogs:
        h.start()
    router = start_router()
    bus = open_session(router.endpoint)
    try:
        for service in args.services:
            results = []
            for _ in range(args.stops):
                moment = float(rng.uniform(0, args.random)) if args.random else None
                if service == "router":
                    results.append(router_stop(moment))
                else:
                    results.append(one_stop(router, bus, service, data, moment))
            report(service, results, args.hogs)
    finally:
        close_session(bus, 2.0)
        code = stop_router(router)
        quit_hogs.set()
        for h in hogs:
            h.join(5.0)
        print(f"stop_bench_router {'clean' if code == 0 else f'exit {code}'} (the services' one)")
    return 0


def report(service: str, results: list[Stop], hogs: int) -> None:
    """Clean stops (exit 0 within the bound, no token left), the stop times' spread, the
    exit codes, and each unclean stop's moment and log end."""
    clean = sum(r.code == 0 and r.took < STOP_TIMEOUT and not r.token_left for r in results)
    took = np.array([r.took for r in results])
    codes = collections.Counter(r.code for r in results)
    starting = sum(not r.served for r in results)
    print(f"stop_{service} {clean} of {len(results)} clean beside {hogs} hogs ({starting} "
          f"while starting, {len(results) - starting} once up; exit codes "
          f"{dict(sorted(codes.items()))}; took p50 {np.median(took):.2f} p90 "
          f"{np.quantile(took, 0.9):.2f} max {took.max():.2f} s of {STOP_TIMEOUT:g})",
          flush=True)  # fmt: skip
    for r in results:
        if r.code != 0 or r.took >= STOP_TIMEOUT or r.token_left:
            when = "once up" if r.moment is None else f"{r.moment:.2f} s after the spawn"
            print(f"  unclean: {when}: exit {r.code} in {r.took:.2f} s, token left "
                  f"{r.token_left}\n{r.tail}", flush=True)  # fmt: skip


if __name__ == "__main__":
    sys.exit(main())
