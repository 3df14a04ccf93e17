"""``afford hz KEY``: the rate of a stream as it arrives here (``ros2 topic hz``): messages
per second over a window of the latest arrivals, the spread of the gaps between them
(jitter) and the messages lost, counted from each publisher's header seq."""

from __future__ import annotations

import collections
import json
import sys
import threading
import time

import numpy as np
import zenoh

from bus_schema.header import SeqTracker, peek_header


class Rate:
    """Arrival times of the latest ``window`` messages, and the seq gaps of all of them."""

    def __init__(self, window: int):
        self.arrivals: collections.deque[float] = collections.deque(maxlen=window)
        self.tracker = SeqTracker()
        self.total = 0
        self.lock = threading.Lock()

    def add(self, payload: bytes, now: float) -> None:
        header = peek_header(payload)  # the header only: a frame's bytes are not decoded
        with self.lock:
            self.arrivals.append(now)
            self.total += 1
            if header is not None:
                self.tracker.update(header.source, header.seq)

    def report(self) -> dict | None:
        """Rate (Hz), gaps (min, max, std, ms) over the window; None before two arrivals."""
        with self.lock:
            times = np.array(self.arrivals)
            lost, total = self.tracker.lost, self.total
        if len(times) < 2:
            return None
        gaps = np.diff(times)
        return {
            "rate": (len(times) - 1) / (times[-1] - times[0]),
            "min_ms": 1e3 * float(gaps.min()),
            "max_ms": 1e3 * float(gaps.max()),
            "std_ms": 1e3 * float(gaps.std()),
            "window": len(times),
            "received": total,
            "lost": lost,
        }


def cmd_hz(
    session: zenoh.Session,
    key: str,
    window: int,
    count: int,
    interval: float,
    as_json: bool,
    timeout: float,
) -> int:
    """Print the rate on ``key`` every ``interval`` s (``count`` reports, 0: until Ctrl-C);
    exit 1 when nothing arrives within ``timeout`` s."""
    rate = Rate(window)
    sub = session.declare_subscriber(
        key, lambda s: rate.add(s.payload.to_bytes(), time.perf_counter())
    )
    printed = 0
    started = time.monotonic()
    try:
        while count <= 0 or printed < count:
            time.sleep(interval)
            figures = rate.report()
            if figures is None:
                if time.monotonic() - started > timeout:
                    print(f"no messages on {key} within {timeout:g} s", file=sys.stderr)
                    return 1
                continue
            printed += 1
            if as_json:
                print(json.dumps({"key": key, **figures}), flush=True)
            else:
                print(
                    f"{key}: {figures['rate']:.2f} Hz  gaps min {figures['min_ms']:.1f} "
                    f"max {figures['max_ms']:.1f} std {figures['std_ms']:.1f} ms  "
                    f"window {figures['window']}  lost {figures['lost']}",
                    flush=True,
                )
    except KeyboardInterrupt:
        print()
    finally:
        sub.undeclare()
    return 0
