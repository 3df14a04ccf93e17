"""`afford view` on the real services: a recording with the cloud, the boxes (ids, sizes)
and the hands, that Rerun's own tools read back."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import pytest

from services.common.client import call
from tests.procs import REPO

pytestmark = pytest.mark.timeout(300)


def test_view_records_cloud_boxes_and_hands(router, bus, start_service, tmp_path):
    start_service("services.simulator", "simulator", timeout=60)
    start_service("services.kinect", "kinect", timeout=60, AFFORD_RATE_HZ=5)
    start_service("services.calibration", "calibration", timeout=60, AFFORD_DATA_DIR=tmp_path)
    start_service("services.perception", "perception", timeout=60)
    assert call(bus, "icub/calibration/rpc", {"op": "calibrate"}, timeout=120)["rms"] < 0.01
    call(bus, "icub/sim/rpc", {"op": "reset", "seed": 1})
    call(bus, "icub/sim/rpc", {"op": "spawn", "name": "box-cube", "x": -0.3, "y": 0.1})
    call(bus, "icub/sim/rpc", {"op": "settle", "max_time": 2.0})

    output = tmp_path / "view.rrd"
    env = dict(os.environ, PYTHONPATH=str(REPO), **router.env)
    done = subprocess.run(
        [sys.executable, "-m", "afford.cli", "view", "-o", str(output), "--frames", "5"],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert f"wrote {output}" in done.stdout and "5 cloud" in done.stdout

    rerun = shutil.which("rerun", path=str(os.path.dirname(sys.executable)))
    assert rerun, "the rerun CLI comes with rerun-sdk"
    quiet = dict(os.environ, RERUN_ANALYTICS="0")
    verify = subprocess.run(
        [rerun, "rrd", "verify", str(output)], capture_output=True, text=True, timeout=60, env=quiet
    )
    assert verify.returncode == 0, verify.stdout + verify.stderr
    summary, contents = (
        subprocess.run(
            [rerun, "rrd", "print", verbosity, str(output)],
            capture_output=True,
            text=True,
            timeout=60,
            env=quiet,
        ).stdout
        for verbosity in ("-v", "-vvv")
    )
    assert "/world/cloud@Points3D:positions" in summary
    assert "/world/objects@Boxes3D:rotation_axis_angles" in summary
    assert "/world/hands@Points3D:positions" in summary
    assert "id 1: 7x7x7 cm" in contents and "right hand" in contents
