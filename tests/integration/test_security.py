"""The deployment configs of deploy/zenoh on a real router: user/password authentication
with the access-control rule on the simulator's RPC (router-auth.json5), and TLS
(router-tls.json5, client-tls.json5, certificates from deploy/make-certs.sh)."""

from __future__ import annotations

import subprocess
import time

import pytest
import zenoh

from bus_schema import keys
from bus_schema.errors import RpcError
from services.common.bus import close_session, open_session
from services.common.client import call
from tests.conftest import STOP_TIMEOUT, wait_alive
from tests.procs import REPO, Proc, free_port, wait_tcp

DEPLOY = REPO / "deploy"
CREDENTIALS = dict(
    line.split(":", 1)
    for line in (DEPLOY / "zenoh" / "credentials.example.txt").read_text().split()
)


def config_copy(name: str, tmp_path, **paths) -> str:
    """deploy/zenoh/<name> with its relative paths pointed into tmp_path."""
    text = (DEPLOY / "zenoh" / name).read_text()
    for old, new in paths.items():
        text = text.replace(old, str(new))
    out = tmp_path / name
    out.write_text(text)
    return str(out)


def start(module: str, procs: list, **env) -> Proc:
    proc = Proc.module(module, {k: str(v) for k, v in env.items()})
    procs.append(proc)
    return proc


@pytest.fixture
def procs():
    started: list[Proc] = []
    yield started
    for proc in reversed(started):
        code = proc.terminate(STOP_TIMEOUT)
        output = proc.report()
        proc.discard()
        assert code == 0, output


def session_as(monkeypatch, endpoint: str, user: str | None = None, config: str | None = None):
    with monkeypatch.context() as m:
        for name in ("AFFORD_ZENOH_USER", "AFFORD_ZENOH_PASSWORD", "AFFORD_ZENOH_CONFIG"):
            m.delenv(name, raising=False)
        if user:
            m.setenv("AFFORD_ZENOH_USER", user)
            m.setenv("AFFORD_ZENOH_PASSWORD", CREDENTIALS.get(user, "wrong"))
        if config:
            m.setenv("AFFORD_ZENOH_CONFIG", config)
        return open_session(endpoint)


def test_without_credentials_nothing_and_the_sim_rpc_only_for_its_callers(
    tmp_path, procs, monkeypatch
):
    dictionary = tmp_path / "credentials.txt"
    dictionary.write_text((DEPLOY / "zenoh" / "credentials.example.txt").read_text())
    router_conf = config_copy(
        "router-auth.json5", tmp_path, **{"deploy/zenoh/credentials.txt": dictionary}
    )
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    base = {"AFFORD_ROUTER": endpoint, "AFFORD_ROUTER_LISTEN": endpoint}
    start("services.router", procs, AFFORD_ZENOH_CONFIG=router_conf, **base)
    assert wait_tcp(port, 15.0)
    start(
        "services.simulator",
        procs,
        AFFORD_ZENOH_USER="simulator",
        AFFORD_ZENOH_PASSWORD=CREDENTIALS["simulator"],
        **base,
    )

    for user in (None, "intruder"):  # no credentials, unknown user / wrong password
        with pytest.raises(zenoh.ZError):
            session_as(monkeypatch, endpoint, user)

    operator = session_as(monkeypatch, endpoint, "operator")
    planner = session_as(monkeypatch, endpoint, "planner")
    try:
        assert wait_alive(operator, keys.alive("simulator"), 60)
        assert wait_alive(operator, keys.alive("router"), 10)  # its RPC is declared first
        assert call(operator, "icub/router/rpc", {"op": "ping"})["service"] == "router"
        states = []
        sub = operator.declare_subscriber("icub/sim/state", lambda s: states.append(s))
        deadline = time.monotonic() + 10
        while not states and time.monotonic() < deadline:
            time.sleep(0.05)
        sub.undeclare()
        assert states  # the state stream is readable by any authenticated user
        # the simulator answers the planner, so its RPC is up; the ACL drops the operator's
        assert call(planner, "icub/sim/rpc", {"op": "ping"})["service"] == "simulator"
        with pytest.raises(RpcError) as denied:
            call(operator, "icub/sim/rpc", {"op": "ping"}, timeout=3)
        assert denied.value.code == "unavailable"
        assert call(planner, "icub/sim/rpc", {"op": "ping"})["service"] == "simulator"
    finally:
        close_session(operator, 2.0)
        close_session(planner, 2.0)


def test_tls_router_takes_clients_that_trust_the_lab_ca_only(tmp_path, procs, monkeypatch):
    certs = tmp_path / "certs"
    made = subprocess.run(
        ["bash", str(DEPLOY / "make-certs.sh"), "localhost", str(certs)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert made.returncode == 0, made.stderr
    paths = {"deploy/zenoh/certs": certs}
    router_conf = config_copy("router-tls.json5", tmp_path, **paths)
    client_conf = config_copy("client-tls.json5", tmp_path, **paths)
    port = free_port()
    endpoint = f"tls/localhost:{port}"
    start(
        "services.router",
        procs,
        AFFORD_ZENOH_CONFIG=router_conf,
        AFFORD_ROUTER=endpoint,
        AFFORD_ROUTER_LISTEN=f"tls/127.0.0.1:{port}",
    )
    assert wait_tcp(port, 15.0)
    with pytest.raises(zenoh.ZError):  # plain TCP to a TLS port
        session_as(monkeypatch, f"tcp/127.0.0.1:{port}")
    with pytest.raises(zenoh.ZError):  # TLS without the lab's CA
        session_as(monkeypatch, endpoint)
    trusted = session_as(monkeypatch, endpoint, config=client_conf)
    try:
        assert wait_alive(trusted, keys.alive("router"), 15)
        assert call(trusted, "icub/router/rpc", {"op": "ping"})["service"] == "router"
    finally:
        close_session(trusted, 2.0)
