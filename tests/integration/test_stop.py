"""A service stops cleanly within its stated timeout even with an op in flight: the stop's
steps (undeclaring the ports, closing the session) are each bounded by ``close_timeout``
(2 s), so SIGTERM is an exit 0 well inside the suite's 5 s (``STOP_TIMEOUT``). Before,
undeclaring the simulator's RPC port waited for a placements set being computed (a second
per placement) and the process was killed at 5 s (exit -9)."""

from __future__ import annotations

import contextlib
import threading
import time

import pytest

from bus_schema.errors import RpcError
from services.common.client import call
from tests.conftest import STOP_TIMEOUT


def test_a_service_busy_with_a_long_op_exits_0_within_its_timeout(bus, start_service):
    sim = start_service("services.simulator", "simulator", timeout=60)

    def long_op() -> None:  # 60 placements computed: about a minute; its reply never comes
        with contextlib.suppress(RpcError):
            call(bus, "icub/sim/rpc", {"op": "placements", "seed": 3, "total": 60}, timeout=120)

    threading.Thread(target=long_op, daemon=True).start()
    deadline = time.monotonic() + 60
    while "placements: computing" not in sim.text():  # the op is in its handler now
        assert time.monotonic() < deadline, sim.report()
        time.sleep(0.05)
    started = time.monotonic()
    code = sim.terminate(STOP_TIMEOUT)
    took = time.monotonic() - started
    assert code == 0, sim.report()
    assert took < STOP_TIMEOUT, (took, sim.report())
    assert "exiting anyway" in sim.text()  # it said why it did not wait for the op


def test_a_service_killed_mid_op_gives_its_caller_a_clear_error_at_once(bus, start_service):
    """kill -9 while the caller waits on a long op: no hang until the call's timeout, an
    ``unavailable`` naming what happened (Zenoh ends the query when the queryable's
    session is gone); a port nobody serves is told apart."""
    sim = start_service("services.simulator", "simulator", timeout=60)
    result: dict = {}

    def long_op() -> None:
        result["sent"] = time.monotonic()
        try:
            call(bus, "icub/sim/rpc", {"op": "placements", "seed": 4, "total": 60}, timeout=120)
        except RpcError as exc:
            result["error"] = exc
        result["done"] = time.monotonic()

    waiter = threading.Thread(target=long_op, daemon=True)
    waiter.start()
    deadline = time.monotonic() + 60
    while "placements: computing" not in sim.text():
        assert time.monotonic() < deadline, sim.report()
        time.sleep(0.05)
    # a query that ends empty within QUERY_SETTLE of its start reads as "no service serves"
    # (true then too): the op here has run longer than that, as a long op has (seen 2 in 50
    # beside two CPU hogs, killed 20-40 ms after the query was sent)
    time.sleep(max(0.0, result["sent"] + 0.3 - time.monotonic()))
    killed = time.monotonic()
    sim.popen.kill()
    sim.popen.wait(30)  # reaped: the stop at teardown must not find it still exiting
    waiter.join(30)
    assert result["done"] - killed < 5, result  # not the call's 120 s
    assert result["error"].code == "unavailable" and "went away" in str(result["error"])
    with pytest.raises(RpcError, match="no service serves icub/nobody/rpc"):
        call(bus, "icub/nobody/rpc", {"op": "ping"}, timeout=5)


def _caught(pid: int) -> set[int]:
    """The signals process ``pid`` has a handler for (Linux: /proc/<pid>/status SigCgt)."""
    for line in open(f"/proc/{pid}/status"):
        if line.startswith("SigCgt:"):
            mask = int(line.split()[1], 16)
            return {n for n in range(1, 65) if mask >> (n - 1) & 1}
    return set()


@pytest.mark.parametrize("moment", ["at_once", "handler_in", "connected"])
def test_a_stop_while_starting_is_a_clean_exit_and_leaves_nothing_declared(router, bus, moment):
    """SIGTERM at three moments of a Kinect's start: the instant it is spawned (the signal
    held blocked by the spawner until the service's first line installs its handler), as
    soon as the handler is in (mid-imports: numpy, the renderer), and once it has connected
    to the router (ports being declared). Each time: exit 0 within the bound, and no
    liveliness token of it on the bus."""
    import signal

    from bus_schema import keys
    from tests.conftest import wait_alive
    from tests.procs import Proc

    proc = Proc.module("services.kinect", router.env)
    try:
        deadline = time.monotonic() + 60
        if moment == "handler_in":
            while signal.SIGTERM not in _caught(proc.pid):
                assert proc.alive() and time.monotonic() < deadline, proc.report()
                time.sleep(0.002)
        elif moment == "connected":
            while "connecting to router" not in proc.text():
                assert proc.alive() and time.monotonic() < deadline, proc.report()
                time.sleep(0.005)
        started = time.monotonic()
        code = proc.terminate(STOP_TIMEOUT)
        took = time.monotonic() - started
        assert code == 0, proc.report()
        assert took < STOP_TIMEOUT, (took, proc.report())
        assert not wait_alive(bus, keys.alive("kinect"), 1.0), proc.report()
    finally:
        proc.terminate(1.0)
        proc.discard()
