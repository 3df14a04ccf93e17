"""The Kinect emulator over the real bus, mirroring a real simulator process."""

from __future__ import annotations

import threading
import time

import msgpack
import numpy as np
import pytest

from bus_schema.errors import RpcError
from services.common.client import call
from services.kinect.model import KinectModel, look_at

SIM, KINECT = "icub/sim/rpc", "icub/kinect/rpc"
EYE, TARGET = (-1.0, 0.0, 0.45), (-0.3, 0.0, -0.05)


@pytest.fixture
def stack(start_service):
    start_service("services.simulator", "simulator", timeout=60)
    start_service("services.kinect", "kinect", timeout=60, AFFORD_RATE_HZ=10)


def depth_of(reply: dict) -> np.ndarray:
    d = reply["depth"]
    return np.frombuffer(d["data"], "<u2").reshape(d["shape"]).astype(float) / 1000.0


def pixel(point) -> tuple[int, int]:
    model, pose = KinectModel(), look_at(EYE, TARGET)
    cam = np.linalg.inv(pose) @ np.append(point, 1.0)
    return int(round(model.fy * cam[1] / cam[2] + model.cy)), int(
        round(model.fx * cam[0] / cam[2] + model.cx)
    )


def expected_depth(point) -> float:
    return float((np.linalg.inv(look_at(EYE, TARGET)) @ np.append(point, 1.0))[2])


def test_a_grabbed_frame_shows_the_table_and_the_object_at_their_depths(bus, stack):
    call(bus, SIM, {"op": "reset"})
    box = call(bus, SIM, {"op": "spawn", "name": "box-big", "x": -0.35, "y": 0.1})["object"]
    settled = call(bus, SIM, {"op": "settle", "max_time": 1.0})
    reply = call(bus, KINECT, {"op": "grab", "min_sim_time": settled["sim_time"], "noise": False})
    assert reply["sim_time"] >= settled["sim_time"]
    depth = depth_of(reply)
    top_front = np.array(box["pose"]["pos"]) + [-0.09, 0.0, 0.05]  # camera-facing top edge
    face = top_front - [0.0, 0.0, 0.02]  # 2 cm down the face toward the camera
    r, c = pixel(face)
    assert depth[r, c] == pytest.approx(expected_depth(face), abs=0.01)
    table = np.array([-0.45, -0.2, -0.05])  # bare table top
    r, c = pixel(table)
    assert depth[r, c] == pytest.approx(expected_depth(table), abs=0.01)
    assert len(np.unique(depth)) > 100  # not a blank one-colour frame
    rgb = reply["rgb"]
    assert rgb["shape"] == [480, 640, 3]


def test_info_and_stream_with_sequence_numbers(bus, stack):
    info = msgpack.unpackb(
        next(iter(bus.get("icub/kinect/info", timeout=10))).ok.payload.to_bytes()
    )
    assert info["info"]["fx"] == 580.0 and info["renderer"] == "raycast"
    assert info["noise"]["axial_b"] == 0.0019
    seqs, lock = [], threading.Lock()

    def on_frame(sample):
        with lock:
            seqs.append(msgpack.unpackb(sample.payload.to_bytes())["header"]["seq"])

    sub = bus.declare_subscriber("icub/kinect/depth", on_frame)
    try:
        deadline = time.monotonic() + 20
        while len(seqs) < 5 and time.monotonic() < deadline:
            time.sleep(0.05)
        # bad requests in the middle of the stream
        for request, field in (
            ({"op": "grab", "wait": 0}, "wait"),
            ({"op": "move_camera", "eye": [0, 0], "target": [0, 0, 0]}, "eye"),
            ({"op": "move_camera", "eye": [0, 0, float("nan")], "target": [0, 0, 0]}, "eye[2]"),
            ({"op": "grab", "min_sim_time": 1e9, "wait": 0.5}, "min_sim_time"),
        ):
            with pytest.raises(RpcError) as err:
                call(bus, KINECT, request)
            assert err.value.field == field
        with lock:
            before = len(seqs)
        deadline = time.monotonic() + 20
        while len(seqs) < before + 3 and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        sub.undeclare()
    assert len(seqs) >= before + 3  # the stream kept going
    assert seqs == sorted(seqs)


def test_moving_the_camera_changes_what_it_sees(bus, stack):
    call(bus, SIM, {"op": "reset"})
    first = depth_of(call(bus, KINECT, {"op": "grab", "noise": False}))
    call(bus, KINECT, {"op": "move_camera", "eye": [-1.2, 0.3, 0.6], "target": [-0.3, 0.0, -0.05]})
    second = depth_of(call(bus, KINECT, {"op": "grab", "noise": False}))
    assert np.mean(np.abs(first - second) > 0.05) > 0.2


def test_a_seeded_grab_repeats_its_noise_and_an_unseeded_one_does_not(bus, stack):
    call(bus, SIM, {"op": "reset"})
    call(bus, SIM, {"op": "spawn", "name": "box-cube", "x": -0.3, "y": 0.0})
    now = call(bus, SIM, {"op": "settle", "max_time": 1.0})["sim_time"]
    seeded = [
        depth_of(call(bus, KINECT, {"op": "grab", "min_sim_time": now, "seed": s}))
        for s in (7, 7, 8)
    ]
    assert np.array_equal(seeded[0], seeded[1])  # the same scene and seed: the same frame
    assert not np.array_equal(seeded[0], seeded[2])
    free = [depth_of(call(bus, KINECT, {"op": "grab", "min_sim_time": now})) for _ in range(2)]
    assert not np.array_equal(free[0], free[1])  # the running generator: fresh noise
    with pytest.raises(RpcError) as info:
        call(bus, KINECT, {"op": "grab", "seed": -2})
    assert info.value.field == "seed"
