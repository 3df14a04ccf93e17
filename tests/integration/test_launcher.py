"""``afford up / list / rpc / read / write / down`` as a user runs them, as subprocesses."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import msgpack
import pytest

from services.common.bus import close_session, open_session
from tests.procs import REPO, free_port

COMPOSE = REPO / "tests" / "fixtures" / "compose.echo.yaml"


class Afford:
    """Runs ``afford`` commands against one private stack (own port, own data folder)."""

    def __init__(self, data_dir: Path):
        self.endpoint = f"tcp/127.0.0.1:{free_port()}"
        self.env = dict(os.environ)
        self.env.update(
            AFFORD_DATA_DIR=str(data_dir),
            AFFORD_ROUTER=self.endpoint,
            AFFORD_ROUTER_LISTEN=self.endpoint,
            AFFORD_COMPOSE=str(COMPOSE),
            PYTHONPATH=str(REPO),
        )
        self.state_file = data_dir / "run" / "state.json"

    def __call__(self, *args: str, timeout: float = 60) -> subprocess.CompletedProcess:
        return subprocess.run(
            [sys.executable, "-m", "afford.cli", *args],
            cwd=REPO,
            env=self.env,
            capture_output=True,
            text=True,
            timeout=timeout,
        )

    def state(self) -> dict:
        return json.loads(self.state_file.read_text())


@pytest.fixture
def afford(tmp_path):
    runner = Afford(tmp_path)
    try:
        yield runner
    finally:
        if (tmp_path / "run" / "launcher.pid").exists():
            runner("down")


def test_up_list_rpc_restart_down(afford):
    up = afford("up")
    assert up.returncode == 0, up.stdout + up.stderr
    assert "echo" in up.stdout and "up" in up.stdout

    listed = afford("list")
    assert listed.returncode == 0, listed.stderr
    assert "icub/alive/echo/main" in listed.stdout and "icub/alive/router/main" in listed.stdout

    reply = afford("rpc", "icub/echo/rpc", '{"op": "echo", "text": "hello", "values": [1, 2]}')
    assert reply.returncode == 0, reply.stderr
    assert json.loads(reply.stdout) == {
        "text": "hello",
        "total": 3.0,
        "shape": [],
        "array_sum": 0.0,
    }
    bad = afford("rpc", "icub/echo/rpc", '{"op": "echo"}')
    assert bad.returncode == 1
    assert json.loads(bad.stdout)["error"]["field"] == "text"
    assert "rendezvous(n: int" in afford("rpc", "icub/echo/rpc", "help").stdout

    old_pid = afford.state()["services"]["echo"]["pid"]
    os.kill(old_pid, signal.SIGKILL)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        echo = afford.state()["services"]["echo"]
        if echo["status"] == "up" and echo["pid"] != old_pid:
            break
        time.sleep(0.2)
    assert echo["status"] == "up" and echo["restarts"] == 1, echo
    listed = afford("list")
    assert "icub/alive/echo/main" in listed.stdout, listed.stdout
    assert afford("status").returncode == 0

    pids = [s["pid"] for s in afford.state()["services"].values()]
    down = afford("down")
    assert down.returncode == 0, down.stdout + down.stderr
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    assert all(s["status"] == "stopped" for s in afford.state()["services"].values())
    assert afford("status").returncode == 1


def test_read_write_ping_wait(afford):
    assert afford("up").returncode == 0
    read = afford("read", "icub/echo/ticks", "--envelope", "-n", "3")
    assert read.returncode == 0, read.stderr
    lines = read.stdout.strip().splitlines()
    assert len(lines) == 3
    seqs = [json.loads(line.split("} ", 1)[1])["header"]["seq"] for line in lines]
    assert seqs == sorted(seqs) and seqs[-1] - seqs[0] == 2
    assert "3 messages, 0 lost" in read.stderr

    got = afford("get", "icub/echo/rpc")  # a queryable answers an empty query too
    assert got.returncode == 0 and "error" in got.stdout  # ...with an Error: the request was empty
    assert afford("get", "icub/nothing/here", "--timeout", "1").returncode == 1
    ping = afford("ping", "echo", "-n", "2")
    assert ping.returncode == 0 and "2 pings" in ping.stdout, ping.stdout + ping.stderr
    assert afford("wait", "echo", "--timeout", "5").returncode == 0
    assert afford("wait", "nobody", "--timeout", "1").returncode == 1

    session = open_session(afford.endpoint)
    received = []
    sub = session.declare_subscriber("demo/cmd", lambda s: received.append(s.payload.to_bytes()))
    try:
        # a publication made before the router knows the subscription is not routed: write
        # until one arrives (the event), not after a fixed wait
        for _ in range(10):
            wrote = afford("write", "demo/cmd", '{"speed": 0.5}')
            assert wrote.returncode == 0, wrote.stderr
            deadline = time.monotonic() + 2
            while not received and time.monotonic() < deadline:
                time.sleep(0.05)
            if received:
                break
    finally:
        sub.undeclare()
        close_session(session, 2.0)
    message = msgpack.unpackb(received[0])
    assert message["speed"] == 0.5 and message["header"]["schema"] == "cli.write"


def test_unknown_service_and_bad_json_are_clear_errors(afford):
    up = afford("up", "nosuch")
    assert up.returncode != 0
    assert "unknown services ['nosuch']" in up.stdout + up.stderr
    assert afford("up").returncode == 0
    bad = afford("rpc", "icub/echo/rpc", "{not json")
    assert bad.returncode != 0 and "not valid JSON" in bad.stderr


def test_a_service_that_cannot_start_is_reported_with_its_log(afford):
    afford.env["AFFORD_COMPOSE"] = str(REPO / "tests" / "fixtures" / "compose.crash.yaml")
    afford.env["AFFORD_START_TIMEOUT"] = "5"
    up = afford("up")
    assert up.returncode == 1
    assert "crasher" in up.stdout and "failed" in up.stdout
    assert "crasher: no config found" in up.stdout  # the tail of its log is shown
    assert afford("status").returncode == 1  # and nothing was left running


def test_run_brings_the_stack_up_shows_health_and_takes_it_down(afford):
    run = afford("run")
    assert run.returncode == 0, run.stdout + run.stderr
    assert "icub/alive/echo/main" in run.stdout
    assert "stack stopped" in run.stdout
    assert all(s["status"] == "stopped" for s in afford.state()["services"].values())


def test_hz_write_at_a_rate_read_a_field_restart_logs_and_json(afford):
    """The ROS 2 user's daily verbs on a running stack: ``hz`` (the echo service ticks at
    20 Hz; a writer at 25 Hz), ``write --rate``, ``read --field``, ``restart`` (a new pid),
    ``logs --tail`` of every service, and ``--json`` listings."""
    assert afford("up").returncode == 0
    hz = afford("hz", "icub/echo/ticks", "--json", "-n", "3")
    assert hz.returncode == 0, hz.stderr
    reports = [json.loads(line) for line in hz.stdout.splitlines()]
    assert len(reports) == 3 and 16 <= reports[-1]["rate"] <= 24, reports
    assert reports[-1]["lost"] == 0 and reports[-1]["window"] >= 2

    writer = subprocess.Popen(
        [sys.executable, "-m", "afford.cli", "write", "demo/rate", '{"v": 1}', "--rate", "25"],
        cwd=REPO,
        env=afford.env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        hz = afford("hz", "demo/rate", "--json", "-n", "3", "--timeout", "30")
    finally:
        writer.send_signal(signal.SIGINT)  # Ctrl-C: the writer says what it sent and stops
        out, _ = writer.communicate(timeout=30)
    assert hz.returncode == 0, hz.stderr
    last = json.loads(hz.stdout.splitlines()[-1])
    assert 20 <= last["rate"] <= 30 and last["lost"] == 0, last  # within 20 % of 25 Hz
    assert writer.returncode == 0 and "messages on demo/rate" in out, out
    quiet = afford("hz", "demo/nobody", "-n", "1", "--timeout", "2")
    assert quiet.returncode == 1 and "no messages on demo/nobody" in quiet.stderr

    read = afford("read", "icub/echo/ticks", "--field", "header.seq", "-n", "3")
    assert read.returncode == 0, read.stderr
    seqs = [int(v) for v in read.stdout.split()]
    assert len(seqs) == 3 and seqs[2] - seqs[0] == 2
    bad = afford("read", "icub/echo/ticks", "--field", "header.nope", "-n", "1")
    assert bad.returncode == 2 and "no 'nope' in 'header.nope'" in bad.stderr, bad.stderr

    old = afford.state()["services"]["echo"]["pid"]
    restarted = afford("restart", "echo")
    assert restarted.returncode == 0, restarted.stdout + restarted.stderr
    echo = afford.state()["services"]["echo"]
    assert echo["status"] == "up" and echo["pid"] != old and echo["restarts"] == 0, echo
    with pytest.raises(ProcessLookupError):
        os.kill(old, 0)
    assert afford("wait", "echo", "--timeout", "10").returncode == 0
    unknown = afford("restart", "nosuch")
    assert unknown.returncode == 1 and "no service 'nosuch'" in unknown.stderr

    logs = afford("logs", "--tail", "2")
    assert logs.returncode == 0, logs.stderr
    prefixes = [line.split(" | ", 1)[0].strip() for line in logs.stdout.splitlines()]
    assert set(prefixes) == {"router", "echo"} and prefixes.count("echo") == 2, logs.stdout
    echo_log = afford("logs", "echo").stdout
    assert echo_log.count("--- start") == 2  # the first start and the restart

    status = json.loads(afford("status", "--json").stdout)
    assert status["services"]["echo"]["status"] == "up" and status["launcher_pid"]
    listed = json.loads(afford("list", "--json").stdout)
    assert {"service": "echo", "instance": "main", "token": "icub/alive/echo/main"} in listed
