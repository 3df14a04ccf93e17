"""Crashes during learning, on a stack the launcher runs (`afford up`, the real compose.yaml):
kill -9 of the concept service, of one of its learner worker processes and of the
affordance service while they learn. The caller gets a clear error or a finished answer,
never a hang; the launcher restarts what it runs; no half-written model is loaded; nothing
stored is lost; and learning again gives the models an undisturbed run gave (same seed)."""

from __future__ import annotations

import os
import signal
import threading
import time

import msgspec
import psutil
import pytest

from bus_schema.errors import RpcError
from services.affordance.store import ExperienceStore, default_path
from services.common.bus import close_session, open_session
from services.common.client import Client
from tests.integration.experiment import collect
from tests.integration.test_faults import kill_and_wait_restart
from tests.integration.test_launcher import Afford

pytestmark = pytest.mark.timeout(900)

RUN = "c"
LEARN = {"trials": 6, "epochs": 5, "seed": 0, "timeout": 600}  # 30 maps: the workers busy a while
#: a learn whose maps keep the workers busy for seconds, so that a worker killed once it has
#: worked 0.3 s dies with jobs in flight (with LEARN's the maps can be done by then)
LONG = dict(LEARN, epochs=60)
INTERACTIONS = 4 * 2 * 6  # objects x placements x behaviors


@pytest.fixture(scope="module")
def stack(tmp_path_factory):
    """The whole stack up on a private port and data folder, a small preset collected and
    the affordance predictors trained; the undisturbed learn's reply as the reference."""
    data = tmp_path_factory.mktemp("learn-crash")
    afford = Afford(data)
    afford.env.pop("AFFORD_COMPOSE")  # the real compose.yaml
    afford.env["AFFORD_RATE_HZ"] = "5"
    session = None
    try:
        up = afford("up", timeout=300)
        assert up.returncode == 0, up.stdout + up.stderr
        collect(afford.env, "--run", RUN, "--objects", "4", "--placements", "2")
        session = open_session(afford.endpoint)
        client = Client(session, "icub", timeout=600)
        trained = client.affordance.train(run=RUN, seed=0, timeout=600)
        reference = client.concept.learn(run=RUN, **LEARN)
        yield afford, data, client, trained, reference
    finally:
        if session is not None:
            close_session(session, 2.0)
        down = afford("down", timeout=120)
        assert down.returncode == 0, down.stdout + down.stderr


def figures(reply) -> dict:
    """A reply's content without its timings."""
    out = msgspec.to_builtins(reply)
    out.pop("seconds", None)
    return out


def in_background(call) -> tuple[threading.Thread, dict]:
    """Run ``call`` on a thread; its reply or RpcError lands in the dict."""
    out: dict = {}

    def target():
        try:
            out["reply"] = call()
        except RpcError as exc:
            out["error"] = exc

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    return thread, out


def workers(pid: int) -> list[psutil.Process]:
    """The learner worker processes of ``pid`` (loky's, not its resource trackers)."""
    out = []
    for child in psutil.Process(pid).children(recursive=True):
        try:
            if any("popen_loky" in part for part in child.cmdline()):
                out.append(child)
        except psutil.Error:
            continue
    return out


def busy_worker(pid: int, out: dict, timeout: float = 300.0) -> psutil.Process:
    """A learner worker process of ``pid`` once one has worked 0.3 s of CPU since it was
    first seen (a count, not a rate: under a loaded machine a worker gets a slice of a
    core); fails at once should the call in flight (``out``) end first."""
    deadline = time.monotonic() + timeout
    first: dict[int, float] = {}
    while time.monotonic() < deadline:
        assert not out, f"the call ended before a worker was seen busy: {out}"
        for child in workers(pid):
            try:
                cpu = sum(child.cpu_times()[:2])
            except psutil.Error:
                continue
            if cpu > first.setdefault(child.pid, cpu) + 0.3:
                return child
        time.sleep(0.05)
    raise AssertionError(f"no worker process of {pid} got busy within {timeout} s")


def stored(data) -> int:
    store = ExperienceStore(default_path(data))
    try:
        return store.count(RUN)
    finally:
        store.close()


def no_partial_models(data) -> None:
    assert not list((data / "models").glob("*.tmp")), list((data / "models").glob("*"))


def test_the_concept_service_killed_mid_learn(stack):
    afford, data, client, _, reference = stack
    pid = afford.state()["services"]["concept"]["pid"]
    thread, out = in_background(lambda: client.concept.learn(run=RUN, **LEARN))
    busy_worker(pid, out)  # mid-learn: its maps are being made
    children = psutil.Process(pid).children(recursive=True)  # workers and resource trackers
    kill_and_wait_restart(afford, "concept")
    thread.join(60)
    assert not thread.is_alive(), "the learn call hung after its service was killed"
    assert "reply" not in out
    assert out["error"].code == "unavailable" and "went away" in out["error"].message
    # its worker processes do not outlive it (each would hold its memory for nothing)
    gone, alive = psutil.wait_procs(children, timeout=30)
    assert not alive, f"workers of the killed service still running: {alive}"
    # the restarted service serves the last whole model, with nothing half-written beside
    no_partial_models(data)
    assert client.concept.categories().model == reference.model
    again = client.concept.learn(run=RUN, **LEARN)
    assert figures(again) == figures(reference)
    assert stored(data) == INTERACTIONS


def test_a_learner_worker_killed_mid_learn(stack):
    afford, data, client, _, reference = stack
    before = afford.state()["services"]["concept"]
    thread, out = in_background(lambda: client.concept.learn(run=RUN, **LONG))
    os.kill(busy_worker(before["pid"], out).pid, signal.SIGKILL)
    thread.join(120)
    assert not thread.is_alive(), "the learn call hung after a worker was killed"
    error = out.get("error")
    assert error is not None and error.code == "aborted", out
    assert "worker process died" in error.message and "learn` again" in error.message
    # the service itself lives on and still serves the model it had
    now = afford.state()["services"]["concept"]
    assert (now["pid"], now["restarts"]) == (before["pid"], before["restarts"])
    assert client.concept.categories().model == reference.model
    no_partial_models(data)
    again = client.concept.learn(run=RUN, **LEARN)  # a fresh pool of workers
    assert figures(again) == figures(reference)


def test_the_affordance_service_killed_mid_learn(stack):
    """The concept service learns from the affordance service's store and predictions:
    killed under it, the learn answers or says which service failed; the restarted
    affordance service serves its last whole model and every stored interaction."""
    afford, data, client, trained, reference = stack
    pid = afford.state()["services"]["concept"]["pid"]
    thread, out = in_background(lambda: client.concept.learn(run=RUN, **LEARN))
    busy_worker(pid, out)
    kill_and_wait_restart(afford, "affordance")
    thread.join(300)
    assert not thread.is_alive(), "the learn call hung after the affordance service was killed"
    if "error" in out:
        assert out["error"].code == "unavailable" and "affordance" in out["error"].message
    else:  # it had asked for all it needed before the kill
        assert figures(out["reply"]) == figures(reference)
    no_partial_models(data)
    assert client.affordance.info().model == trained.model
    assert stored(data) == INTERACTIONS
    assert figures(client.affordance.train(run=RUN, seed=0)) == figures(trained)
    assert figures(client.concept.learn(run=RUN, **LEARN)) == figures(reference)
