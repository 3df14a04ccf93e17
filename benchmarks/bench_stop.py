"""Does every service stop cleanly on SIGTERM, under load, every time?

    python benchmarks/bench_stop.py [--stops 50] [--services simulator kinect ...]

A router on a free loopback port; then per service, ``--stops`` times: start it (``python -m
services.<name>``), wait for its liveliness token, load it (a thread sending its RPC port
``ping`` and ``stats`` queries back to back; the simulator also a placements set being
computed, an op that runs for a minute), send SIGTERM, and time the exit. A stop is clean
when the process exits 0 within the suite's 5 s (its ``close_timeout`` is 2 s per step of
the stop: undeclaring, closing the session). Prints per service the clean stops of all and
the slowest stop, as ``name value unit`` lines. ``router`` (in the default list, last): a
router started on a fresh port each time, loaded through two client sessions (its own RPC
port's ``ping`` and ``stats`` back to back, and a 300 kB sample published to a subscriber
every 10 ms, a depth stream's size), then sent SIGTERM the same way.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from bus_schema import keys  # noqa: E402
from bus_schema.errors import RpcError  # noqa: E402
from services.common.bus import close_session, open_session  # noqa: E402
from services.common.client import Client  # noqa: E402
from tests.conftest import STOP_TIMEOUT, start_router, stop_router, wait_alive  # noqa: E402
from tests.procs import Proc  # noqa: E402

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


def one_stop(router, bus, service: str, data: Path) -> tuple[int, float]:
    env = {**router.env, "AFFORD_DATA_DIR": str(data), "AFFORD_CONSOLE_LISTEN": "127.0.0.1:0"}
    proc = Proc.module(f"services.{service}", env)
    try:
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
        return code, took
    finally:
        proc.terminate(1.0)
        proc.discard()


def stream(session, stop: threading.Event) -> None:
    """A depth frame's worth of bytes published every 10 ms (a subscriber takes them)."""
    pub = session.declare_publisher("bench/stop/frames")
    payload = bytes(300_000)
    while not stop.wait(0.01):
        pub.put(payload)


def router_stop() -> tuple[int, float]:
    router = start_router()
    a, b = open_session(router.endpoint), open_session(router.endpoint)
    b.declare_subscriber("bench/stop/frames", lambda _: None)
    stop = threading.Event()
    loaders = [
        threading.Thread(target=load, args=(a, keys.router_rpc(), stop), daemon=True),
        threading.Thread(target=stream, args=(a, stop), daemon=True),
    ]
    try:
        for t in loaders:
            t.start()
        time.sleep(0.5)  # the load flowing
        started = time.monotonic()
        code = stop_router(router)
        return code, time.monotonic() - started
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
    args = parser.parse_args()
    data = Path(tempfile.mkdtemp(prefix="bench-stop-"))
    router = start_router()
    bus = open_session(router.endpoint)
    try:
        for service in args.services:
            if service == "router":
                results = [router_stop() for _ in range(args.stops)]
            else:
                results = [one_stop(router, bus, service, data) for _ in range(args.stops)]
            clean = sum(code == 0 and took < STOP_TIMEOUT for code, took in results)
            slowest = max(took for _, took in results)
            codes = sorted({code for code, _ in results})
            print(f"stop_{service} {clean} of {len(results)} clean (exit codes {codes}; "
                  f"slowest {slowest:.2f} s of {STOP_TIMEOUT:g})", flush=True)  # fmt: skip
    finally:
        close_session(bus, 2.0)
        code = stop_router(router)
        print(f"stop_bench_router {'clean' if code == 0 else f'exit {code}'} (the services' one)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
