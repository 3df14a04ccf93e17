"""`afford graph` and `afford top` on real services, and the `stats` op behind top."""

from __future__ import annotations

import os
import subprocess
import sys
import time

from services.common.client import call
from tests.procs import REPO


def afford(router, *args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(REPO), **router.env)
    return subprocess.run(
        [sys.executable, "-m", "afford.cli", *args],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )


def test_graph_top_and_stats(router, bus, start_service, tmp_path):
    start_service("services.simulator", "simulator", timeout=60)
    start_service("services.kinect", "kinect", timeout=60, AFFORD_RATE_HZ=5)

    graph = afford(router, "graph")
    assert graph.returncode == 0, graph.stderr
    assert graph.stdout.startswith("flowchart LR")
    assert 'simulator -->|"icub/sim/state"| kinect' in graph.stdout
    assert 'simulator -.->|"icub/sim/scene"| kinect' in graph.stdout
    assert "perception" not in graph.stdout  # only what runs
    page = tmp_path / "graph.html"
    assert afford(router, "graph", "-o", str(page)).returncode == 0
    assert "<code>icub/sim[/{instance}]/state</code>" in page.read_text()

    states = []
    sub = bus.declare_subscriber("icub/sim/state", lambda s: states.append(1))
    try:
        first = call(bus, "icub/sim/rpc", {"op": "stats"})
        deadline = time.monotonic() + 30
        while len(states) < 30 and time.monotonic() < deadline:  # ~1 s of the stream
            time.sleep(0.02)
        second = call(bus, "icub/sim/rpc", {"op": "stats"})
    finally:
        sub.undeclare()
    assert second["pid"] == first["pid"] and second["uptime"] > first["uptime"]
    state_rate = (second["published"]["icub/sim/state"] - first["published"]["icub/sim/state"]) / (
        second["uptime"] - first["uptime"]
    )
    assert 10 < state_rate < 60, state_rate  # the 30 Hz stream, over the measured interval
    assert second["rpc_requests"] == first["rpc_requests"] + 1
    kinect = call(bus, "icub/kinect/rpc", {"op": "stats"})
    assert kinect["received"]["icub/sim/state"] > 0 and kinect["lost"]["icub/sim/state"] == 0

    top = afford(router, "top", "-n", "1", "--interval", "1")
    assert top.returncode == 0, top.stderr
    rows = {line.split()[0]: line.split() for line in top.stdout.splitlines()[1:] if line}
    assert set(rows) == {"router/main", "simulator/main", "kinect/main"}
    head = top.stdout.splitlines()[0].split()
    assert 20 < float(rows["simulator/main"][head.index("pub/s")]) < 40
    assert 20 < float(rows["kinect/main"][head.index("recv/s")]) < 40
