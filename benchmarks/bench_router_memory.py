"""Which traffic grows the router: its C heap over repeated rounds of one kind of traffic.

    python benchmarks/bench_router_memory.py [--ops 2000] [--rounds 4] [--payload 40000]

A real router (``python -m services.router``) on a free loopback port and two client
sessions, as the stack has them; per kind of traffic, ``--rounds`` rounds of ``--ops``
operations of that kind alone, the router's C heap (glibc's live bytes, from its ``stats``
op) and resident size read after each round. The first round warms the pools up; the
slope over the later rounds (MB per 1,000 operations) says whether that kind of traffic
leaves something behind in the router. Kinds: ``query`` (a query with a ``--payload``-byte
request and reply, as ``record`` is), ``query-small`` (a ping), ``query-many`` (one query
that three queryables answer), ``publish`` (a ``--payload``-byte sample to one subscriber),
``subscribe`` (a subscriber declared and undeclared, as perception's lazy mode does),
``token`` (a liveliness token declared and undeclared), ``liveliness-get`` (the tokens
under a key asked for, as every instance lookup does), ``session`` (a client session opened
and closed, as every ``afford`` command does), ``session-payload`` (the same, sending one
``--payload``-byte query before it goes, as every ``afford collect`` does).
Prints ``router_<kind> heap A -> B MiB; slope S MB per 1,000 ops (rss ...)``.
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time
from pathlib import Path

import numpy as np
import zenoh

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from bus_schema import keys  # noqa: E402
from bus_schema.errors import RpcError  # noqa: E402
from bus_schema.rpc import Stats, StatsReply  # noqa: E402
from services.common.bus import close_session, open_session  # noqa: E402
from services.common.client import call  # noqa: E402
from tests.procs import Proc, free_port, wait_tcp  # noqa: E402


def router_heap(session: zenoh.Session) -> tuple[float, float]:
    reply = call(session, keys.rpc("router", "icub", "main"), Stats(), StatsReply, timeout=10)
    return reply.heap_mb, reply.rss_mb


def wait_router(session: zenoh.Session, timeout: float = 20.0) -> None:
    """Until the router's RPC port answers (it is declared after the router listens)."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            router_heap(session)
            return
        except RpcError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)


def traffic(kind: str, router: str, a: zenoh.Session, b: zenoh.Session, payload: bytes):
    """One operation of ``kind`` (a callable), with what it needs declared once."""
    if kind in ("query", "query-small"):
        body = payload if kind == "query" else b"ping"
        b.declare_queryable("bench/q", lambda q: q.reply("bench/q", body), complete=True)

        def op():
            replies = [
                r.ok.payload.to_bytes() for r in a.get("bench/q", payload=body, timeout=10.0)
            ]
            if replies != [body]:
                raise SystemExit(f"a query got {len(replies)} replies, not its one")

        return op
    if kind == "publish":
        got = threading.Semaphore(0)
        b.declare_subscriber("bench/p", lambda _: got.release())
        pub = a.declare_publisher("bench/p", congestion_control=zenoh.CongestionControl.BLOCK)
        for _ in range(100):  # until the router has routed the subscriber to the publisher
            pub.put(payload)
            if got.acquire(timeout=0.1):
                break
        else:
            raise SystemExit("the subscriber got nothing in 10 s")

        def op():
            pub.put(payload)
            if not got.acquire(timeout=10.0):
                raise SystemExit("a sample did not arrive within 10 s")

        return op
    if kind == "liveliness-get":  # as `afford list` and every instance lookup ask
        tokens = [b.liveliness().declare_token(f"bench/alive/{i}") for i in range(3)]

        def op():
            got = list(a.liveliness().get("bench/alive/**", timeout=10.0))
            if len(got) != len(tokens):
                raise SystemExit(f"a liveliness get saw {len(got)} tokens, not {len(tokens)}")

        return op
    if kind == "query-many":  # one query answered by three queryables (a wildcard key)
        for i in range(3):
            b.declare_queryable(f"bench/m/{i}", lambda q, i=i: q.reply(f"bench/m/{i}", b"x"))

        def op():
            got = list(a.get("bench/m/*", timeout=10.0))
            if len(got) != 3:
                raise SystemExit(f"a query got {len(got)} replies, not 3")

        return op
    if kind == "subscribe":
        return lambda: b.declare_subscriber("bench/s", lambda _: None).undeclare()
    if kind == "token":
        return lambda: b.liveliness().declare_token("bench/alive").undeclare()
    if kind == "session":
        return lambda: close_session(open_session(router), 2.0)
    if kind == "session-payload":  # as each `afford collect`: a session that sends, then goes
        b.declare_queryable("bench/q", lambda q: q.reply("bench/q", b"ok"), complete=True)

        def op():
            c = open_session(router)
            try:
                replies = list(c.get("bench/q", payload=payload, timeout=10.0))
                if len(replies) != 1 or replies[0].ok is None:
                    raise SystemExit("a new session's query got no reply")
            finally:
                close_session(c, 2.0)

        return op
    raise ValueError(f"unknown kind {kind!r}")


KINDS = ("query", "query-small", "query-many", "publish", "subscribe", "token",
         "liveliness-get", "session", "session-payload")  # fmt: skip


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ops", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--payload", type=int, default=40000)
    parser.add_argument("--kinds", default=",".join(KINDS))
    args = parser.parse_args()
    payload = os.urandom(args.payload)
    for kind in args.kinds.split(","):
        port = free_port()
        router = f"tcp/127.0.0.1:{port}"
        proc = Proc(
            [sys.executable, "-m", "services.router"],
            env={"AFFORD_ROUTER_LISTEN": router, "AFFORD_ROUTER": router},
            name="router",
        )
        try:
            if not wait_tcp(port, 20, proc.alive):
                raise SystemExit(f"the router did not listen:\n{proc.text()}")
            a, b = open_session(router, attempts=10), open_session(router, attempts=10)
            wait_router(a)
            op = traffic(kind, router, a, b, payload)
            heaps = []
            for _ in range(args.rounds):
                for _ in range(args.ops):
                    op()
                heaps.append(router_heap(a))
            heap, rss = np.array(heaps).T
            n = np.arange(1, args.rounds) * args.ops / 1000.0
            per = np.polyfit(n, heap[1:] * 1.048576, 1)[0] if args.rounds > 2 else float("nan")
            print(
                f"router_{kind} heap {heap[0]:.1f} -> {heap[-1]:.1f} MiB after round 1; "
                f"slope {per:+.2f} MB per 1,000 ops (rss {rss[0]:.0f} -> {rss[-1]:.0f} MiB)",
                flush=True,
            )
            close_session(a, 2.0)
            close_session(b, 2.0)
        finally:
            proc.terminate()
            proc.discard()
    return 0


if __name__ == "__main__":
    sys.exit(main())
