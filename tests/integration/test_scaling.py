"""AFFORD_INSTANCE=auto: identical replicas (as `docker compose up --scale` starts them)
become whole workers: simulators take main and fresh names, each Kinect and perception
pairs with a simulator that has none of its kind."""

from __future__ import annotations

import threading

import pytest
import zenoh

from bus_schema.errors import RpcError
from services.common.client import call
from tests.conftest import Services

pytestmark = pytest.mark.timeout(300)


class Tokens:
    """The liveliness tokens alive, kept from their events (history first): what the
    pairing is read from, never from a liveliness query's snapshot (one once came back
    with no reply at all, with every service answering pings). ``gone``: each token
    undeclared (a rename drops one)."""

    def __init__(self, bus: zenoh.Session):
        self.live: set[str] = set()
        self.gone: list[str] = []
        self.changed = threading.Condition()
        self.sub = bus.liveliness().declare_subscriber("icub/alive/**", self.on_token, history=True)

    def on_token(self, sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        with self.changed:
            if sample.kind == zenoh.SampleKind.DELETE:
                self.gone.append(key)
                self.live.discard(key)
            else:
                self.live.add(key)
            self.changed.notify_all()

    def instances(self, service: str) -> set[str]:
        return {k.rsplit("/", 1)[1] for k in self.live if k.split("/")[2] == service}

    def wait(self, service: str, n: int, timeout: float = 90) -> set[str]:
        """The instances of ``service`` once ``n`` are alive (AssertionError naming what
        was alive after ``timeout`` s)."""
        with self.changed:
            if not self.changed.wait_for(lambda: len(self.instances(service)) >= n, timeout):
                raise AssertionError(f"{n} {service} instances not up in {timeout} s: {self.live}")
            return self.instances(service)

    def close(self) -> None:
        self.sub.undeclare()


def test_replicas_with_auto_instances_pair_into_workers(router, bus):
    """Two simulators, then two Kinects and two perceptions started at once (they race):
    one of each per simulator, read from the token events. The teardown is each service's
    SIGTERM within the suite's stop bound; one that outlives it is reported with its log,
    whose end is its thread dump (``services.common.node.watch_the_stop``)."""
    services = Services(router, bus)  # names are chosen by the replicas: nothing to wait for
    tokens = Tokens(bus)
    try:
        env = {"AFFORD_INSTANCE": "auto", "AFFORD_RATE_HZ": "2"}
        for _ in range(2):
            services.start("services.simulator", "simulator", wait=False, **env)
        sims = tokens.wait("simulator", 2)
        for service in ("kinect", "kinect", "perception", "perception"):  # at once: they race
            services.start(f"services.{service}", service, wait=False, **env)
        kinects = tokens.wait("kinect", 2)
        perceptions = tokens.wait("perception", 2)
        assert "main" in sims and len(sims) == 2
        assert kinects == sims and perceptions == sims  # one of each per simulator
        other = (sims - {"main"}).pop()
        assert other.startswith("s") and len(other) == 7
        for name in sims:  # each answers on its worker's keys
            key = "icub/kinect/rpc" if name == "main" else f"icub/kinect/{name}/rpc"
            assert call(bus, key, {"op": "ping"})["instance"] == name
        assert tokens.gone == [], tokens.gone  # no token was given up (a rename drops one)
        assert tokens.instances("simulator") == sims  # still the two named
    finally:
        tokens.close()
        failures = services.stop_all()
        assert not failures, "\n".join(failures)


def test_planner_and_language_acting_through_a_named_worker(router, bus):
    """`afford up --workers 2` gives the planner and the language service AFFORD_WORKER=w1:
    they act through w1's simulator and perception and reach the shared concept and
    affordance services (which have no instance in their keys); both come up and answer."""
    services = Services(router, bus)
    try:
        services.start("services.affordance", "affordance")
        services.start("services.concept", "concept")
        services.start("services.planner", "planner", AFFORD_WORKER="w1")
        services.start("services.language", "language", AFFORD_WORKER="w1")
        goal = {"op": "plan", "goal": {"kind": "offset", "dy": 0.05}}
        with pytest.raises(RpcError) as refused:  # w1's simulator is not up: said by name
            call(bus, "icub/planner/rpc", goal, timeout=30)
        assert refused.value.code == "unavailable", refused.value
        assert "icub/sim/w1/rpc" in refused.value.message
        answer = call(
            bus, "icub/language/rpc", {"op": "ask", "text": "what is object 1?"}, timeout=30
        )
        assert answer["status"] == "refused" and "w1" in answer["answer"], answer
    finally:
        failures = services.stop_all()
        assert not failures, "\n".join(failures)
