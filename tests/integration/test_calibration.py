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
    assert info.value.code == "unavailable" and "kinect" in str(info.value).lower()
    reply = next(iter(bus.get("icub/calibration/w9/transform", timeout=10)))
    assert msgpack.unpackb(reply.ok.payload.to_bytes())["valid"] is False
