"""Does a service grow under repeated requests? RSS per 1,000 requests, by request class.

Starts a router and one service (default: the simulator) on a free loopback port, sends
each class of request on its own (after a warm-up of the class), and prints the RSS slope
over the rounds (MB per 1,000 requests: a leak keeps a positive slope; a pool filled once
does not) with the total growth.

    .venv/bin/python benchmarks/bench_growth.py [--service simulator] [--requests 3000]

Classes: ping; a well-formed op (state); spawn + remove (the engine's bodies); bad requests
the fuzz test sends (1.2 MB float lists, 4.8 MB blobs, 3,000-field maps, unknown ops).
"""

from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import msgpack
import numpy as np
import psutil

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from bus_schema import keys  # noqa: E402
from services.common.bus import close_session, open_session  # noqa: E402
from services.common.client import call_raw  # noqa: E402


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def classes(service: str) -> dict[str, list[bytes]]:
    big = 300_000
    bad = {
        "floats 2.4 MB": msgpack.packb({"op": "spawn", "values": [0.5] * big}),
        "blob 4.8 MB": msgpack.packb({"op": "spawn", "blob": b"\x00" * (big * 16)}),
        "map 3,000 fields": msgpack.packb({"op": "spawn", **{f"k{i}": i for i in range(3000)}}),
        "unknown op": msgpack.packb({"op": "juggle"}),
    }
    good = {"ping": msgpack.packb({"op": "ping"})}
    if service == "simulator":
        good["state"] = msgpack.packb({"op": "state"})
        good["spawn+remove"] = msgpack.packb(
            {"op": "spawn", "name": "box-cube", "x": -0.3, "y": 0.0}
        )
    return {name: (v if isinstance(v, list) else [v]) for name, v in {**good, **bad}.items()}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--service", default="simulator")
    ap.add_argument("--requests", type=int, default=3000, help="per class, after its warm-up")
    ap.add_argument("--warmup", type=int, default=300)
    args = ap.parse_args()

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    env = dict(os.environ, PYTHONPATH=str(REPO), AFFORD_ROUTER=endpoint,
               AFFORD_ROUTER_LISTEN=endpoint, AFFORD_LOG_LEVEL="WARNING")  # fmt: skip
    procs = [subprocess.Popen([sys.executable, "-m", "services.router"], env=env)]
    time.sleep(1.0)
    procs.append(subprocess.Popen([sys.executable, "-m", f"services.{args.service}"], env=env))
    session = open_session(endpoint)
    try:
        token = keys.alive(args.service, None)
        deadline = time.monotonic() + 60
        while not any(r.ok for r in session.liveliness().get(token, timeout=1.0)):
            if time.monotonic() > deadline:
                raise SystemExit(f"{args.service} did not come up")
        key = keys.rpc(args.service)
        service = psutil.Process(procs[1].pid)
        print(f"# {args.service}: RSS per class, {args.requests} requests after {args.warmup}")
        for name, payloads in classes(args.service).items():
            sent = 0

            def send(n: int, name: str = name, payload: bytes = payloads[0]) -> None:
                nonlocal sent
                for _ in range(n):
                    if name == "spawn+remove":  # the body appears and goes
                        reply = msgpack.unpackb(call_raw(session, key, payload, 30))
                        remove = {"op": "remove", "object": reply["object"]["id"]}
                        call_raw(session, key, msgpack.packb(remove), 30)
                    else:
                        call_raw(session, key, payload, 30)
                    sent += 1

            send(args.warmup)
            rounds, rss = [], []
            step = max(1, args.requests // 6)
            for _ in range(6):
                send(step)
                rounds.append(sent - args.warmup)
                rss.append(service.memory_info().rss / 2**20)
            slope = float(np.polyfit(rounds, rss, 1)[0]) * 1000
            print(
                f"growth_{name.replace(' ', '_')} {slope:+.2f} MB/1000 requests "
                f"(total {rss[-1] - rss[0]:+.1f} MB over {rounds[-1] - rounds[0]}, "
                f"RSS {rss[-1]:.0f} MB)",
                flush=True,
            )
    finally:
        close_session(session, 2.0)
        for proc in reversed(procs):
            proc.terminate()
            proc.wait(10)
    return 0


if __name__ == "__main__":
    sys.exit(main())
