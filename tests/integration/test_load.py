"""Load beside the experiment: while a collection runs on two workers, four clients call the
simulator's ``state``, the planner's ``plan`` and the language service's ``ask`` as fast as
they can. Nothing the collection stores may be lost or doubled, no service may die, the
collection's own calls stay fast, and every reply the clients get is an answer or a clear
refusal (never ``internal``)."""

from __future__ import annotations

import os
import threading
import time
from collections import Counter

import pytest

from afford.experiment.collect import preset_objects
from afford.experiment.collector import Worker, collect, plan
from bus_schema.errors import RpcError
from core.features import LAYOUT
from services.common.bus import close_session, open_session
from services.common.client import Client
from tests.conftest import Services

pytestmark = pytest.mark.timeout(600)

CLIENTS = int(os.environ.get("AFFORD_LOAD_CLIENTS", "4"))  # 0: the unloaded baseline
OBJECTS, PLACEMENTS = 12, 2  # 144 interactions, the clients flat out from first to last
# p99 of each of the collection's own ops, ms. Measured on this 2-core machine (2026-12-16):
# the slowest op is sim.act, p99 585 ms alone (AFFORD_LOAD_CLIENTS=0) and 664 ms beside the
# four clients; perception.snapshot 144 / 502 ms. The bound leaves room for a busy machine
# (a CPU hog beside the suite) at 4.5 times the loaded figure.
P99_BOUND_MS = 3_000.0
# What a client may be told while nothing is learned yet or a service is busy: each a
# refusal naming what to do, or the client's own timeout when the port was slow to answer.
CLEAR = {"not_ready", "not_found", "unavailable", "timeout"}


def hammer(
    router: str, stop: threading.Event, seen: Counter, times: list, stamps: list, failures: list
):
    """One client: the three calls in turn, flat out, until ``stop``."""
    session = open_session(router)
    client = Client(session, timeout=10.0)
    calls = [
        ("sim.state", lambda: client.sim.state()),
        (
            "planner.plan",
            lambda: client.planner.plan(goal={"kind": "offset", "dy": 0.1}, object=0),
        ),
        ("language.ask", lambda: client.language.ask(text="what is object 1?")),
    ]
    try:
        while not stop.is_set():
            for name, fn in calls:
                started = time.perf_counter()
                try:
                    fn()
                    outcome = "ok"
                except RpcError as exc:
                    outcome = exc.code
                    if exc.code not in CLEAR or not exc.message:
                        failures.append(f"{name}: {exc.code}: {exc.message}")
                seen[(name, outcome)] += 1
                times.append(time.perf_counter() - started)
                stamps.append(time.monotonic())
    finally:
        close_session(session, 5.0)


def test_a_collection_on_two_workers_holds_under_four_flat_out_clients(router, bus, tmp_path):
    """About a minute here: a stack of ten services and 144 interactions under load, enough
    for the collection's first and last tenths to be compared."""
    services = Services(router, bus)
    data = {"AFFORD_DATA_DIR": tmp_path}
    try:
        for instance in (None, "w2"):  # the planner and the language service use the main one
            services.start("services.simulator", "simulator", instance, timeout=90)
            services.start("services.kinect", "kinect", instance, timeout=90, AFFORD_RATE_HZ=5)
            services.start("services.calibration", "calibration", instance, timeout=90, **data)
            services.start("services.perception", "perception", instance, timeout=90)
        for service in ("affordance", "concept", "planner", "language"):
            services.start(f"services.{service}", service, timeout=90, **data)
        pids = [p.pid for p in services.procs]

        client = Client(bus)
        sim = client.sim
        placements = sim.placements(seed=0, timeout=900).placements
        chosen = []
        for name in preset_objects(sim.catalogue().objects, OBJECTS):
            chosen += [p for p in placements if p.name == name and p.reachable][:PLACEMENTS]
        tasks = plan(chosen, 0)
        client.affordance.begin_run(run="load", layout=LAYOUT, config={})
        for instance in (None, "w2"):
            Worker(client, instance, 1).calibrate()

        stop = threading.Event()
        seen: Counter = Counter()
        times: list[float] = []
        stamps: list[float] = []  # when each client call ended (monotonic s)
        failures: list[str] = []
        clients = [
            threading.Thread(
                target=hammer,
                args=(router.endpoint, stop, seen, times, stamps, failures),
                daemon=True,
            )
            for _ in range(CLIENTS)
        ]
        started = time.monotonic()
        for thread in clients:
            thread.start()
        try:
            progress = collect(client, "load", tasks, [None, "w2"], frames=1)
            collected = time.monotonic() - started
        finally:
            stop.set()  # the clients stop when the collection ends: it ran loaded throughout
            for thread in clients:
                thread.join(30)
        loaded = collected

        latency = progress.latency()
        answered = sum(seen.values())
        print(f"\ncollection: {len(tasks)} interactions in {collected:.1f} s on 2 workers")
        if times:
            ordered = sorted(times)
            p50, p99 = ordered[len(ordered) // 2], ordered[int(0.99 * len(ordered))]
            print(f"clients: {answered} calls in {loaded:.0f} s ({answered / loaded:.0f}/s)")
            print(f"  p50 / p99 {1e3 * p50:.0f} / {1e3 * p99:.0f} ms; replies {dict(seen)}")
        for op, t in latency.items():
            print(f"  {op:<22} {t['n']:>5} p50 {t['p50']:>7.1f} p99 {t['p99']:>7.1f} ms")

        # nothing lost, nothing doubled: the store holds each planned interaction once
        stored = client.affordance.keys(run="load", timeout=60).keys
        assert len(stored) == len(set(map(tuple, stored))) == len(tasks)
        assert {tuple(k) for k in stored} == {
            (t.object, t.placement, t.behavior, t.seed) for t in tasks
        }
        assert progress.abandoned == [] and progress.done == len(tasks)
        # no service died or was replaced
        assert [p.name for p in services.procs if not p.alive()] == []
        assert [p.pid for p in services.procs] == pids
        # the collection's own calls stayed fast
        slow = {op: t["p99"] for op, t in latency.items() if t["p99"] > P99_BOUND_MS}
        assert slow == {}, f"p99 over {P99_BOUND_MS:.0f} ms: {slow}"
        if not CLIENTS:
            return  # the baseline: nothing more to check
        # the clients loaded the stack for the whole collection (answers came in its first
        # and its last tenth), many calls each, and every reply was an answer or a clear
        # refusal
        ended = started + collected
        assert min(stamps) < started + 0.1 * collected, "no load at the start"
        assert any(ended - 0.1 * collected < t <= ended + 10 for t in stamps), "none at the end"
        assert answered > 10 * CLIENTS, seen
        assert {name for name, _ in seen} == {"sim.state", "planner.plan", "language.ask"}
        assert failures == [], failures[:5]
        assert seen[("sim.state", "ok")] > 0
    finally:
        failures_at_stop = services.stop_all()
        assert not failures_at_stop, "\n".join(failures_at_stop)
