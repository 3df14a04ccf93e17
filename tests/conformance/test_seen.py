"""Conformance over the bus: on each engine, the calibration's reaches work and every
catalogue object spawned is seen by the Kinect and perception where it stands."""

from __future__ import annotations

import numpy as np
import pytest

from services.common.client import call
from sim.objects import load_catalogue

SIM, CAL, PER = "icub/sim/rpc", "icub/calibration/rpc", "icub/perception/rpc"
#: two at a time, 37 cm apart (perception's own limit, objects that touch, is issue 43's)
SPOTS = [(-0.28, 0.15, 0.3), (-0.45, -0.15, 0.8)]


@pytest.fixture
def stack(engine, start_service, tmp_path):
    start_service("services.simulator", "simulator", timeout=60, AFFORD_ENGINE=engine)
    start_service("services.kinect", "kinect", timeout=60, AFFORD_RATE_HZ=10)
    start_service("services.calibration", "calibration", timeout=60, AFFORD_DATA_DIR=tmp_path)
    start_service("services.perception", "perception", timeout=60)
    return engine


@pytest.mark.timeout(600)
def test_every_catalogue_object_is_seen_where_it_stands(bus, stack):
    assert call(bus, SIM, {"op": "info"})["engine"] == stack
    assert call(bus, CAL, {"op": "calibrate"}, timeout=120)["rms"] < 0.01
    names = list(load_catalogue())
    for start in range(0, len(names), len(SPOTS)):
        batch = names[start : start + len(SPOTS)]
        call(bus, SIM, {"op": "reset"})
        call(bus, PER, {"op": "reset_tracks"})
        for name, (x, y, yaw) in zip(batch, SPOTS, strict=False):
            call(bus, SIM, {"op": "spawn", "name": name, "x": x, "y": y, "yaw": yaw})
        call(bus, SIM, {"op": "settle", "max_time": 1.0})
        truth = call(bus, SIM, {"op": "objects"})["objects"]
        settled = call(bus, SIM, {"op": "state"})["sim_time"]
        snap = call(bus, PER, {"op": "snapshot", "min_sim_time": settled}, timeout=120)
        present = [o for o in snap["objects"] if o["presence"] > 0]
        assert len(present) == len(batch), (batch, len(present))
        for obj in truth:
            pos = obj["pose"]["pos"]
            error = min(np.hypot(o["box"][0] - pos[0], o["box"][1] - pos[1]) for o in present)
            assert error < 0.012, (obj["name"], error)
