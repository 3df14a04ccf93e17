"""Fixtures that start real processes: a Zenoh router, services, and a client session.

``router``: the real router (``python -m services.router``) on a free loopback port.
``start_service(module, **env)``: a real service process connected to it, returned once its
liveliness token is seen; on teardown it gets SIGTERM and must exit 0.
``bus``: a client session to the router.
Each process's output is printed when its test fails.
"""

from __future__ import annotations

import signal
import time
from collections.abc import Iterator

import pytest
import zenoh

from bus_schema import keys
from bus_schema.sim import ENGINES
from services.common.bus import close_session, open_session
from tests.procs import Proc, free_port, wait_tcp

# A suite started in the background by a shell without job control (`cmd &`, as a CI runner
# or `nohup` may start it) inherits SIGINT ignored, and so would every CLI process a test
# starts and then stops with Ctrl-C: they would never stop. Python's own handler back, so
# the children start with the default disposition as from a terminal.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

STOP_TIMEOUT = 5.0
_started: list[Proc] = []


@pytest.hookimpl(tryfirst=True, hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if report.failed:
        for proc in _started:
            report.sections.append((f"output of {proc.name}", proc.text()))


class Router:
    def __init__(self, port: int, proc: Proc):
        self.port = port
        self.endpoint = f"tcp/127.0.0.1:{port}"
        self.proc = proc

    @property
    def env(self) -> dict[str, str]:
        return {"AFFORD_ROUTER": self.endpoint, "AFFORD_ROUTER_LISTEN": self.endpoint}


def start_router(attempts: int = 3) -> Router:
    """The router on a free port; another port when the one picked was taken between the
    pick and the router's bind (test processes running side by side pick at once)."""
    tried = 0
    while True:
        port = free_port()
        endpoint = f"tcp/127.0.0.1:{port}"
        proc = Proc.module(
            "services.router", {"AFFORD_ROUTER_LISTEN": endpoint, "AFFORD_ROUTER": endpoint}
        )
        _started.append(proc)
        ready = wait_tcp(port, 15.0, alive=proc.alive)
        if ready:  # accepting; now wait for its token, declared once its stop handlers are in
            session = open_session(endpoint)
            ready = wait_alive(session, keys.alive("router"), 15.0)
            close_session(session, 2.0)
        if ready:
            return Router(port, proc)
        report = proc.report()
        proc.terminate()
        _started.remove(proc)
        tried += 1
        if "cannot listen" not in report or tried == attempts:
            raise RuntimeError(f"router did not come up on {endpoint}\n{report}")


def stop_router(r: Router) -> int:
    code = r.proc.terminate(STOP_TIMEOUT)
    if r.proc in _started:
        _started.remove(r.proc)
    return code


@pytest.fixture
def router() -> Iterator[Router]:
    yield from _router_for_a_scope()


def _router_for_a_scope() -> Iterator[Router]:
    r = start_router()
    try:
        yield r
    finally:
        code = stop_router(r)
        output = r.proc.report()
        r.proc.discard()
        assert code == 0, output


@pytest.fixture
def bus(router: Router) -> Iterator[zenoh.Session]:
    session = open_session(router.endpoint)
    try:
        yield session
    finally:
        close_session(session, 2.0)


def wait_alive(session: zenoh.Session, key: str, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for reply in session.liveliness().get(key, timeout=1.0):
            if reply.ok is not None:
                return True
        time.sleep(0.05)
    return False


class Services:
    """Starts ``python -m module`` processes on a router and stops them all in reverse."""

    def __init__(self, router: Router, bus: zenoh.Session):
        self.router, self.bus = router, bus
        self.procs: list[Proc] = []

    def start(
        self,
        module: str,
        service: str,
        instance: str | None = None,
        timeout: float = 30.0,
        wait: bool = True,
        **env,
    ) -> Proc:
        full_env = dict(self.router.env)
        if instance:
            full_env["AFFORD_INSTANCE"] = instance
        full_env.update({k: str(v) for k, v in env.items()})
        proc = Proc.module(module, full_env)
        _started.append(proc)
        self.procs.append(proc)
        token = keys.alive(service, instance)
        if wait and not wait_alive(self.bus, token, timeout):
            raise AssertionError(
                f"{module} showed no token {token} within {timeout} s\n{proc.report()}"
            )
        return proc

    def start_stack(self, data, kinect_hz: int = 5) -> None:
        """The nine services of the whole stack, with ``data`` as their data folder (the
        console on a port the system picks: its ``info`` op names it)."""
        self.start("services.simulator", "simulator", timeout=60)
        self.start("services.kinect", "kinect", timeout=60, AFFORD_RATE_HZ=kinect_hz)
        self.start("services.calibration", "calibration", timeout=60, AFFORD_DATA_DIR=data)
        self.start("services.perception", "perception", timeout=60)
        self.start("services.affordance", "affordance", AFFORD_DATA_DIR=data)
        self.start("services.concept", "concept", AFFORD_DATA_DIR=data)
        self.start("services.planner", "planner")
        self.start("services.language", "language")
        self.start(
            "services.console", "console", AFFORD_CONSOLE_LISTEN="127.0.0.1:0", AFFORD_DATA_DIR=data
        )

    def stop_all(self) -> list[str]:
        """Stop every process (SIGTERM, then SIGKILL); the failures to exit 0 on SIGTERM."""
        failures = []
        for proc in reversed(self.procs):
            was_alive = proc.alive()
            code = proc.terminate(STOP_TIMEOUT)
            _started.remove(proc)
            if was_alive and code != 0:
                failures.append(f"{proc.name} exited {code} on SIGTERM\n{proc.report()}")
            proc.discard()
        self.procs.clear()
        return failures


@pytest.fixture
def start_service(router: Router, bus: zenoh.Session):
    """Factory: start ``python -m module`` with env, wait for its token, stop it after."""
    services = Services(router, bus)
    yield services.start
    failures = services.stop_all()
    assert not failures, "\n".join(failures)


@pytest.fixture(scope="module")
def module_router() -> Iterator[Router]:
    """A router shared by the tests of one module (for stacks that are slow to build)."""
    yield from _router_for_a_scope()


@pytest.fixture(scope="module")
def module_bus(module_router: Router) -> Iterator[zenoh.Session]:
    session = open_session(module_router.endpoint)
    try:
        yield session
    finally:
        close_session(session, 2.0)


@pytest.fixture(scope="module", params=ENGINES)
def engine(request) -> str:
    """Each physics engine in turn (``bus_schema.sim.ENGINES``): a test that takes it runs
    on every engine, the module's tests grouped by engine."""
    return request.param
