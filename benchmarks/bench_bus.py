"""Bus figures through the real router: RPC round trips and Kinect-sized frame streams.

    python benchmarks/bench_bus.py [--seconds 10] [--samples 2000]

Prints ``name value unit`` lines:
- RPC round trip p50/p99 for 100 B and 1 MB payloads (a queryable that echoes the payload,
  in its own process, through the router);
- 640x480 uint16 depth frames published at 30 Hz for ``--seconds`` with DROP and with BLOCK
  congestion control: frames sent, received and lost (from header sequence numbers);
- the same frames published flat out for 3 s (a burst), where DROP's losses show.
Each publisher and responder is a separate process started with ``spawn``.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bus_schema.arrays import NDArray, encode_array  # noqa: E402
from bus_schema.codec import Codec  # noqa: E402
from bus_schema.header import Message, SeqTracker  # noqa: E402

ECHO_KEY = "bench/echo"
FRAME_KEY = "bench/depth"


class Frame(Message):
    SCHEMA = "bench.Frame"
    VERSION = 1
    depth: NDArray


def responder(endpoint: str, ready: mp.Event, stop: mp.Event) -> None:
    from services.common.bus import close_session, open_session

    session = open_session(endpoint)

    def on_query(query):
        query.reply(ECHO_KEY, query.payload.to_bytes() if query.payload is not None else b"")
        query.drop()

    session.declare_queryable(ECHO_KEY, on_query, complete=True)
    ready.set()
    stop.wait()
    close_session(session, 2.0)


def frame_publisher(endpoint: str, congestion: str, hz: float, seconds: float, sent) -> None:
    from services.common.bus import StreamPublisher, close_session, open_session

    session = open_session(endpoint)
    pub = StreamPublisher(session, FRAME_KEY, Frame, "bench/pub", congestion)
    rng = np.random.default_rng(0)
    depth = encode_array(rng.integers(500, 4000, size=(480, 640), dtype=np.uint16))
    time.sleep(0.5)  # let the subscription reach us
    started = time.perf_counter()
    n = 0
    while time.perf_counter() - started < seconds:
        pub.publish(depth=depth)
        n += 1
        if hz > 0:
            next_at = started + n / hz
            time.sleep(max(0.0, next_at - time.perf_counter()))
    sent.value = n
    time.sleep(0.5)  # let the last frames drain before the session goes
    close_session(session, 2.0)


def percentile(values: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(values), q))


def bench_rpc(session, samples: int) -> None:
    from services.common.client import call_raw

    for size, n in ((100, samples), (1_000_000, max(50, samples // 10))):
        payload = bytes(size)
        for _ in range(20):
            call_raw(session, ECHO_KEY, payload)
        times = []
        for _ in range(n):
            started = time.perf_counter()
            reply = call_raw(session, ECHO_KEY, payload)
            times.append(1e3 * (time.perf_counter() - started))
            assert len(reply) == size
        label = "100B" if size == 100 else "1MB"
        print(f"rpc_{label}_p50 {percentile(times, 50):.3f} ms")
        print(f"rpc_{label}_p99 {percentile(times, 99):.3f} ms  (n={n})")


def bench_frames(ctx, session, endpoint: str, congestion: str, hz: float, seconds: float) -> dict:
    codec = Codec(Frame, finite=False)
    tracker = SeqTracker()
    lock = threading.Lock()
    last = [0.0]

    def on_sample(sample) -> None:
        frame = codec.decode(sample.payload.to_bytes())
        with lock:
            tracker.update(frame.header.source, frame.header.seq)
            last[0] = time.perf_counter()

    sub = session.declare_subscriber(FRAME_KEY, on_sample)
    sent = ctx.Value("i", 0)
    proc = ctx.Process(target=frame_publisher, args=(endpoint, congestion, hz, seconds, sent))
    proc.start()
    proc.join(seconds + 30)
    time.sleep(0.5)
    sub.undeclare()
    with lock:
        # frames lost at the tail never show as a gap; count them from the sent total
        lost = sent.value - tracker.received
        return {
            "sent": sent.value,
            "received": tracker.received,
            "lost": lost,
            "gaps": tracker.lost,
        }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--samples", type=int, default=2000)
    args = parser.parse_args()

    from services.common.bus import close_session, open_session
    from tests.procs import Proc, free_port, wait_tcp

    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    router = Proc.module(
        "services.router", {"AFFORD_ROUTER_LISTEN": endpoint, "AFFORD_LOG_LEVEL": "WARNING"}
    )
    ctx = mp.get_context("spawn")
    stop = ctx.Event()
    ready = ctx.Event()
    echo = None
    try:
        if not wait_tcp(port, 15):
            raise SystemExit(router.report())
        echo = ctx.Process(target=responder, args=(endpoint, ready, stop))
        echo.start()
        ready.wait(30)
        session = open_session(endpoint)
        time.sleep(0.3)
        bench_rpc(session, args.samples)
        for congestion, hz, seconds, label in (
            ("drop", 30.0, args.seconds, "30hz"),
            ("block", 30.0, args.seconds, "30hz"),
            ("drop", 0.0, 3.0, "burst"),
            ("block", 0.0, 3.0, "burst"),
        ):
            r = bench_frames(ctx, session, endpoint, congestion, hz, seconds)
            name = f"frames_{label}_{congestion}"
            print(f"{name}_sent {r['sent']} frames  (640x480 uint16, {seconds:g} s)")
            print(f"{name}_received {r['received']} frames")
            print(f"{name}_lost {r['lost']} frames  ({100 * r['lost'] / max(1, r['sent']):.1f} %)")
            print(f"{name}_rate {r['received'] / seconds:.1f} frames/s")
        close_session(session, 2.0)
    finally:
        stop.set()
        if echo is not None:
            echo.join(5)
        router.terminate()
    return 0


if __name__ == "__main__":
    sys.exit(main())
