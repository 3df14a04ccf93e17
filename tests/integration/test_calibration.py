"""Calibration over the real bus: simulator + Kinect + calibration, checked against the
camera pose the test gave the Kinect (which no service but the Kinect knows)."""

from __future__ import annotations

import msgpack
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bus_schema.errors import RpcError
from services.common.client import call
from services.kinect.model import look_at

CAL = "icub/calibration/rpc"


def errors(reply: dict, eye, target) -> tuple[float, float]:
    """Rotation (deg) and translation (m) error of a fitted camera-to-robot transform."""
    fitted = np.array(reply["camera_to_robot"]).reshape(4, 4)
    truth = look_at(eye, target)
    rotation = Rotation.from_matrix(fitted[:3, :3].T @ truth[:3, :3]).magnitude()
    return float(np.degrees(rotation)), float(np.linalg.norm(fitted[:3, 3] - truth[:3, 3]))


@pytest.fixture
def stack(start_service, tmp_path):
    start_service("services.simulator", "simulator", timeout=60)
    start_service("services.kinect", "kinect", timeout=60, AFFORD_RATE_HZ=5)
    return start_service(
        "services.calibration", "calibration", timeout=60, AFFORD_DATA_DIR=tmp_path
    )


def test_calibration_recovers_the_camera_pose_and_follows_a_moved_camera(bus, stack, tmp_path):
    reply = call(bus, CAL, {"op": "calibrate"}, timeout=120)
    rot, trans = errors(reply, (-1.0, 0.0, 0.45), (-0.3, 0.0, -0.05))
    assert rot < 1.0 and trans < 0.01, (rot, trans, reply["rms"])
    assert reply["markers"] >= 12 and reply["rms"] < 0.01
    served = msgpack.unpackb(
        next(iter(bus.get("icub/calibration/transform", timeout=10))).ok.payload.to_bytes()
    )
    assert served["valid"] and served["camera_to_robot"] == reply["camera_to_robot"]
    assert (tmp_path / "calibration" / "main.json").exists()

    moved = ([-1.1, 0.25, 0.55], [-0.3, 0.05, -0.05])
    call(bus, "icub/kinect/rpc", {"op": "move_camera", "eye": moved[0], "target": moved[1]})
    again = call(bus, CAL, {"op": "calibrate"}, timeout=120)
    rot, trans = errors(again, *moved)
    assert rot < 1.0 and trans < 0.01, (rot, trans, again["rms"])


def test_a_table_with_objects_is_refused_before_anything_moves(bus, stack):
    sim = "icub/sim/rpc"
    call(bus, sim, {"op": "reset", "seed": 0})
    placed = [
        call(bus, sim, {"op": "spawn", "name": name, "x": -0.30, "y": y})["object"]
        for name, y in (("ball-large", 0.13), ("box-cube-small", 0.0), ("cup-mug-small", -0.13))
    ]
    call(bus, sim, {"op": "settle", "max_time": 2.0})
    before = call(bus, sim, {"op": "state"})
    with pytest.raises(RpcError) as info:
        call(bus, CAL, {"op": "calibrate"}, timeout=120)
    assert info.value.code == "conflict", info.value
    assert "object 1 (ball-large)" in info.value.message and "reset" in info.value.message
    after = call(bus, sim, {"op": "state"})
    assert after["joints"] == before["joints"]  # no arm moved
    for was, now in zip(before["objects"], after["objects"], strict=True):
        assert now["pose"] == was["pose"], (was, now)  # nothing nudged
    assert len(placed) == len(after["objects"])
    call(bus, sim, {"op": "reset", "seed": 0})  # cleared: it calibrates
    assert call(bus, CAL, {"op": "calibrate"}, timeout=120)["rms"] < 0.01


def test_bad_poses_are_refused(bus, stack):
    with pytest.raises(RpcError) as info:
        call(bus, CAL, {"op": "calibrate", "poses": [[2, 0.0, 0.0, 0.0]]})
    assert info.value.field == "poses[0]"
    with pytest.raises(RpcError) as info:
        call(bus, CAL, {"op": "calibrate", "poses": [[0, float("nan"), 0.0, 0.0]]})
    assert info.value.field == "poses[0][1]"


def test_an_instance_without_its_simulator_and_kinect_answers_unavailable(bus, start_service):
    start_service("services.calibration", "calibration", instance="w9", timeout=60)
    with pytest.raises(RpcError) as info:
        call(bus, "icub/calibration/w9/rpc", {"op": "calibrate"}, timeout=60)
    # the simulator is asked first (is the table clear?), and named
    assert info.value.code == "unavailable" and "icub/sim/w9" in str(info.value), info.value
    reply = next(iter(bus.get("icub/calibration/w9/transform", timeout=10)))
    assert msgpack.unpackb(reply.ok.payload.to_bytes())["valid"] is False
