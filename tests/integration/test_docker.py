"""The stack in Docker, for real: start the engine if it is not running (and stop what was
started), build the image with deploy/docker-build.sh (a debootstrap base, a host
wheelhouse), bring compose.yaml up (host network: everything stays on loopback), run a
behavior through the simulator and a perception snapshot over the bus from the host, scale
the worker to 2 (AFFORD_INSTANCE=auto), take it down. Then the same stack on a swarm
(`docker swarm init` on this one node, `afford swarm --workers 2` -> `docker stack deploy`):
a short collection from the host over the two replicated workers, then `docker stack rm`.

Opt-in (``AFFORD_DOCKER_TESTS=1``, as root): the first build takes ~10 minutes here
(debootstrap, a 550 MB wheelhouse), more than the suite's CI budget allows; later runs
reuse the base image, the wheels and Docker's layer cache.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from pathlib import Path

import pytest

from services.common.bus import alive_instances, close_session, open_session
from services.common.client import call
from tests.procs import REPO, free_port

pytestmark = [
    pytest.mark.timeout(1800),
    pytest.mark.skipif(
        os.environ.get("AFFORD_DOCKER_TESTS") != "1",
        reason="opt-in: AFFORD_DOCKER_TESTS=1 (builds the image: ~10 min the first time)",
    ),
]

SOCKET = "unix:///var/run/docker.sock"


def engine_up() -> bool:
    return subprocess.run(["docker", "info"], capture_output=True, timeout=30).returncode == 0


@pytest.fixture(scope="module")
def engine(tmp_path_factory):
    """A running Docker engine; one this fixture started is stopped after."""
    if engine_up():
        yield None
        return
    assert shutil.which("dockerd"), "no Docker engine installed"
    root = Path("/var/lib/docker-afford")
    root.mkdir(parents=True, exist_ok=True)
    log = tmp_path_factory.mktemp("dockerd") / "dockerd.log"
    with open(log, "wb") as out:
        proc = subprocess.Popen(
            ["dockerd", "--data-root", str(root), "--host", SOCKET],
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
    try:
        deadline = time.monotonic() + 60
        while not engine_up():
            assert proc.poll() is None and time.monotonic() < deadline, log.read_text()
            time.sleep(0.5)
        yield proc
    finally:
        proc.terminate()
        proc.wait(60)


def compose(env, *args, timeout=600) -> str:
    done = subprocess.run(
        ["docker-compose", "-f", str(REPO / "compose.yaml"), *args],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout + done.stderr


def wait_for(session, want: dict[str, int], timeout: float = 240) -> dict[str, set[str]]:
    """Until each service in ``want`` has that many live instances."""
    deadline = time.monotonic() + timeout
    while True:
        found: dict[str, set[str]] = {}
        for service, instance in alive_instances(session):
            found.setdefault(service, set()).add(instance)
        if all(len(found.get(s, ())) >= n for s, n in want.items()):
            return found
        assert time.monotonic() < deadline, (want, found)
        time.sleep(1.0)


@pytest.fixture(scope="module")
def image(engine) -> str:
    """afford:latest, built by deploy/docker-build.sh (the layer cache makes a rebuild quick)."""
    build = subprocess.run(
        ["bash", str(REPO / "deploy" / "docker-build.sh")],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=1500,
    )
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    return "afford:latest"


def compose_env(tmp_path, **extra: str) -> tuple[str, dict[str, str]]:
    """(the router's endpoint on a free port, the environment a compose project of its
    own runs with: its data in ``tmp_path``, one unscaled instance of each service)."""
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    env = dict(
        os.environ,
        COMPOSE_PROJECT_NAME=f"afford{port}",
        AFFORD_ROUTER=endpoint,
        AFFORD_ROUTER_LISTEN=endpoint,
        AFFORD_DATA_DIR=str(tmp_path),
        AFFORD_INSTANCE="",
        **extra,
    )
    return endpoint, env


def test_compose_up_behavior_snapshot_scale_down(image, tmp_path):
    endpoint, env = compose_env(tmp_path)
    try:
        compose(env, "up", "-d", "--no-build")
        session = open_session(endpoint, attempts=120)
        try:
            services = ("router", "simulator", "kinect", "calibration", "perception")
            wait_for(session, dict.fromkeys(services, 1))
            sim = "icub/sim/rpc"
            calibrated = call(session, "icub/calibration/rpc", {"op": "calibrate"}, timeout=180)
            assert calibrated["rms"] < 0.01  # first: the arm sweeps the table while calibrating
            call(session, sim, {"op": "reset", "seed": 0})
            box = call(session, sim, {"op": "spawn", "name": "box-cube", "x": -0.3, "y": 0.1})
            call(session, sim, {"op": "settle", "max_time": 2.0})
            snap = call(session, "icub/perception/rpc", {"op": "snapshot"}, timeout=60)
            seen = [o for o in snap["objects"] if o["presence"] > 0]
            assert len(seen) == 1 and abs(seen[0]["box"][1] - 0.1) < 0.01
            act = {"op": "act", "behavior": "push-left", "object": box["object"]["id"]}
            acted = call(session, sim, act, timeout=120)
            assert acted["effect"] == "moved-left" and acted["samples"]["shape"][0] > 10

            env["AFFORD_INSTANCE"] = "auto"
            scale = ["--scale", "simulator=2", "--scale", "kinect=2"]
            scale += ["--scale", "calibration=2", "--scale", "perception=2"]
            compose(env, "up", "-d", "--no-build", *scale)
            found = wait_for(session, dict.fromkeys(("simulator", "kinect", "perception"), 2))
            assert "main" in found["simulator"] and found["kinect"] == found["simulator"]
            for name in found["simulator"]:
                key = sim if name == "main" else f"icub/sim/{name}/rpc"
                assert call(session, key, {"op": "ping"})["instance"] == name
        finally:
            close_session(session, 2.0)
    finally:
        compose(env, "down", "--timeout", "20")


def test_compose_runs_the_simulator_on_mujoco(image, tmp_path):
    """The image carries the second physics engine: compose hands AFFORD_ENGINE to the
    simulator, which says so and pushes a box left on it."""
    endpoint, env = compose_env(tmp_path, AFFORD_ENGINE="mujoco")
    try:
        compose(env, "up", "-d", "--no-build", "router", "simulator")
        session = open_session(endpoint, attempts=120)
        try:
            wait_for(session, {"router": 1, "simulator": 1})
            sim = "icub/sim/rpc"
            info = call(session, sim, {"op": "info"})
            assert info["engine"] == "mujoco" and info["version"] not in ("", "unknown")
            call(session, sim, {"op": "reset", "seed": 0})
            box = call(session, sim, {"op": "spawn", "name": "box-cube", "x": -0.28, "y": 0.1})
            call(session, sim, {"op": "settle", "max_time": 2.0})
            act = {"op": "act", "behavior": "push-left", "object": box["object"]["id"]}
            acted = call(session, sim, act, timeout=120)
            assert acted["effect"] == "moved-left" and acted["engine"] == "mujoco"
        finally:
            close_session(session, 2.0)
    finally:
        compose(env, "down", "--timeout", "20")


def docker(*args: str, timeout: float = 300) -> str:
    done = subprocess.run(["docker", *args], capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, f"docker {' '.join(args)}: {done.stdout}{done.stderr}"
    return done.stdout


@pytest.fixture
def swarm():
    """A single-node swarm (Docker's manager and worker on this host); one this fixture
    made is left after the test."""
    state = docker("info", "--format", "{{.Swarm.LocalNodeState}}").strip()
    made = state != "active"
    if made:
        docker("swarm", "init", "--advertise-addr", "127.0.0.1")
    try:
        yield
    finally:
        if made:
            docker("swarm", "leave", "--force")


def stack_containers(name: str) -> list[str]:
    out = docker("ps", "-q", "--filter", f"label=com.docker.stack.namespace={name}")
    return out.split()


def test_swarm_stack_deploy_collects_over_two_replicated_workers(image, swarm, tmp_path):
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    data = tmp_path / "data"
    data.mkdir()  # a bind source must exist on the node
    env = dict(
        os.environ,
        AFFORD_ROUTER=endpoint,
        AFFORD_ROUTER_LISTEN=endpoint,
        AFFORD_DATA_DIR=str(data),
        AFFORD_LOG_LEVEL="WARNING",
    )
    stack_file = tmp_path / "stack.yaml"
    made = subprocess.run(
        [str(REPO / ".venv" / "bin" / "afford"), "swarm", "--workers", "2", "-o", str(stack_file)],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert made.returncode == 0, made.stderr
    name = f"afford{port}"
    started = time.monotonic()
    docker("stack", "deploy", "-c", str(stack_file), name)
    try:
        session = open_session(endpoint, attempts=120)
        try:
            workers = ("simulator", "kinect", "calibration", "perception")
            found = wait_for(session, {**dict.fromkeys(workers, 2), "affordance": 1}, timeout=300)
            assert found["kinect"] == found["simulator"] == found["perception"]
        finally:
            close_session(session, 2.0)
        up_s = time.monotonic() - started
        collected = subprocess.run(
            [str(REPO / ".venv" / "bin" / "afford"), "collect", "--run", "swarm",
             "--objects", "2", "--frames", "1"],
            cwd=REPO, env=env, capture_output=True, text=True, timeout=900,
        )  # fmt: skip
        out = collected.stdout + collected.stderr
        assert collected.returncode == 0, out
        assert "on 2 worker(s)" in out and "stored 12 interactions in run swarm" in out, out
        print(f"swarm: up in {up_s:.0f} s, 12 interactions over 2 replicas; {out[-400:]}")
    finally:
        docker("stack", "rm", name)
        deadline = time.monotonic() + 120
        while stack_containers(name):  # the swarm stops them after `stack rm` returns
            assert time.monotonic() < deadline, "stack containers still running"
            time.sleep(1.0)
    assert (data / "experience.sqlite").exists()  # the store on the host's bind mount
