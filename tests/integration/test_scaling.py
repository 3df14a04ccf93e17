"""AFFORD_INSTANCE=auto: identical replicas (as `docker compose up --scale` starts them)
become whole workers: simulators take main and fresh names, each Kinect and perception
pairs with a simulator that has none of its kind."""

from __future__ import annotations

import time

import pytest
import zenoh

from bus_schema.errors import RpcError
from services.common.bus import alive_instances
from services.common.client import call
from tests.conftest import Services

pytestmark = pytest.mark.timeout(300)


def instances(bus, service: str) -> set[str]:
    return {i for s, i in alive_instances(bus) if s == service}


def wait_count(bus, service: str, n: int, timeout: float = 90) -> set[str]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        found = instances(bus, service)
        if len(found) >= n:
            return found
        time.sleep(0.3)
    raise AssertionError(f"{n} {service} instances not up in {timeout} s: {found}")


def test_replicas_with_auto_instances_pair_into_workers(router, bus):
    services = Services(router, bus)  # names are chosen by the replicas: nothing to wait for
    gone: list[str] = []  # every token undeclared while the test runs (a rename drops one)
    live: set[str] = set()  # the tokens alive, from the events (not a query's snapshot)

    def on_token(sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        if sample.kind == zenoh.SampleKind.DELETE:
            gone.append(key)
            live.discard(key)
        else:
            live.add(key)

    watch = bus.liveliness().declare_subscriber("icub/alive/**", on_token, history=True)
    try:
        env = {"AFFORD_INSTANCE": "auto", "AFFORD_RATE_HZ": "2"}
        for _ in range(2):
            services.start("services.simulator", "simulator", wait=False, **env)
        sims = wait_count(bus, "simulator", 2)
        for service in ("kinect", "kinect", "perception", "perception"):  # at once: they race
            services.start(f"services.{service}", service, wait=False, **env)
        kinects = wait_count(bus, "kinect", 2)
        perceptions = wait_count(bus, "perception", 2)
        assert "main" in sims and len(sims) == 2
        assert kinects == sims and perceptions == sims  # one of each per simulator
        other = (sims - {"main"}).pop()
        assert other.startswith("s") and len(other) == 7
        for name in sims:  # each answers on its worker's keys
            key = "icub/kinect/rpc" if name == "main" else f"icub/kinect/{name}/rpc"
            assert call(bus, key, {"op": "ping"})["instance"] == name
        assert gone == [], gone  # no token was given up on the way (a rename drops one)
        # and the live simulators are the two named (from the token events: a liveliness
        # query's snapshot once came back with no reply at all, not even the router's own
        # token, with both simulators answering pings: an unanswered query, not a rename)
        assert {k.rsplit("/", 1)[1] for k in live if k.split("/")[2] == "simulator"} == sims
    finally:
        watch.undeclare()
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
