"""Perception over the real bus: simulator, Kinect, calibration and perception processes."""

from __future__ import annotations

import threading
import time

import msgpack
import numpy as np
import pytest

from bus_schema.errors import RpcError
from core.features import LAYOUT
from services import allocator
from services.common.client import call

SIM, CAL, PER = "icub/sim/rpc", "icub/calibration/rpc", "icub/perception/rpc"
SCENE = [("box-cube", -0.30, 0.12, 0.3), ("ball-large", -0.35, -0.15, 0.0),
         ("cup-mug", -0.25, -0.02, 0.0), ("cylinder-pole", -0.42, 0.05, 0.0),
         ("box-flat", -0.45, -0.25, 0.8)]  # fmt: skip


@pytest.fixture
def stack(start_service, tmp_path):
    start_service("services.simulator", "simulator", timeout=60)
    start_service("services.kinect", "kinect", timeout=60, AFFORD_RATE_HZ=10)
    start_service("services.calibration", "calibration", timeout=60, AFFORD_DATA_DIR=tmp_path)
    start_service("services.perception", "perception", timeout=60)


def place(bus, scene) -> list[dict]:
    call(bus, SIM, {"op": "reset"})
    call(bus, PER, {"op": "reset_tracks"})
    spawned = [
        call(bus, SIM, {"op": "spawn", "name": n, "x": x, "y": y, "yaw": yaw})["object"]
        for n, x, y, yaw in scene
    ]
    call(bus, SIM, {"op": "settle", "max_time": 1.0})
    return call(bus, SIM, {"op": "objects"})["objects"], spawned


def nearest(objects, pos):
    return min(objects, key=lambda o: np.hypot(o["box"][0] - pos[0], o["box"][1] - pos[1]))


def test_snapshot_finds_every_object_with_boxes_near_the_truth(bus, stack):
    assert call(bus, CAL, {"op": "calibrate"}, timeout=120)["rms"] < 0.01
    truth, _ = place(bus, SCENE)
    settled = call(bus, SIM, {"op": "state"})["sim_time"]
    snap = call(bus, PER, {"op": "snapshot", "frames": 3, "min_sim_time": settled}, timeout=120)
    present = [o for o in snap["objects"] if o["presence"] > 0]
    assert len(present) == len(SCENE)
    for obj in truth:
        seen = nearest(present, obj["pose"]["pos"])
        error = np.hypot(
            seen["box"][0] - obj["pose"]["pos"][0], seen["box"][1] - obj["pose"]["pos"][1]
        )
        assert error < 0.01, (obj["name"], error)  # with the calibration's 3-4 mm in it
        assert len(seen["features"]) == len(LAYOUT) and seen["features"][-1] == 1.0
    reply = next(iter(bus.get("icub/perception/layout", timeout=10)))
    assert msgpack.unpackb(reply.ok.payload.to_bytes())["names"] == LAYOUT


def test_ids_stay_through_a_push_and_a_ball_taken_away_is_absent(bus, stack):
    call(bus, CAL, {"op": "calibrate"}, timeout=120)
    _, spawned = place(
        bus,
        [
            ("box-cube", -0.28, 0.10, 0.0),
            ("ball-tennis", -0.28, -0.25, 0.0),
            ("cylinder-can", -0.50, 0.25, 0.0),  # out of the pushed box's way
        ],
    )
    before = call(bus, PER, {"op": "snapshot", "frames": 2}, timeout=60)["objects"]
    box_id = nearest(before, (-0.28, 0.10))["id"]
    ball_id = nearest(before, (-0.28, -0.25))["id"]
    can_id = nearest(before, (-0.50, 0.25))["id"]
    seen_during = []
    lock = threading.Lock()

    def on_objects(sample):
        with lock:
            seen_during.append(msgpack.unpackb(sample.payload.to_bytes()))

    sub = bus.declare_subscriber("icub/perception/objects", on_objects)
    try:
        call(
            bus, SIM, {"op": "act", "behavior": "push-left", "object": spawned[0]["id"]}, timeout=60
        )
        call(bus, SIM, {"op": "remove", "object": spawned[1]["id"]})  # gone from the table
        removed = call(bus, SIM, {"op": "state"})["sim_time"]
        deadline = time.monotonic() + 60  # until the stream shows a frame after the removal
        while time.monotonic() < deadline:
            with lock:
                if any(m["header"]["sim_time"] >= removed for m in seen_during):
                    break
            time.sleep(0.05)
    finally:
        sub.undeclare()
    settled = call(bus, SIM, {"op": "state"})["sim_time"]
    after = {
        o["id"]: o
        for o in call(
            bus, PER, {"op": "snapshot", "frames": 2, "min_sim_time": settled}, timeout=60
        )["objects"]
    }
    assert (
        after[box_id]["presence"] == 1.0 and after[box_id]["box"][1] < 0.0
    )  # pushed left, same id
    assert after[can_id]["presence"] == 1.0  # untouched, same id
    assert after[ball_id]["presence"] == 0.0 and not any(after[ball_id]["features"])
    # not dropped: its track kept, with the box it was last seen with and for how long not
    last = after[ball_id]["last_box"]
    assert np.hypot(last[0] + 0.28, last[1] + 0.25) < 0.02
    assert after[ball_id]["unseen_for"] >= 1 and after[box_id]["last_box"] == []
    assert any(m["header"]["sim_time"] >= removed for m in seen_during), "no frame streamed"
    assert all(m["header"]["schema"] == "perception.Objects" for m in seen_during)


def test_touching_objects_are_two_and_one_knocked_over_keeps_its_id(bus, stack):
    """Two cylinders side by side with no gap are seen as two (the crease between them,
    services/perception/segment.py); a tall thin cylinder pushed forward falls (the
    thesis-size run knocks it over at this placement) and is seen lying, on its track."""
    call(bus, CAL, {"op": "calibrate"}, timeout=120)
    _, spawned = place(bus, [("cylinder-tall-thick", -0.32, -0.20, 0.0),
                             ("cylinder-can", -0.32, -0.119, 0.0),
                             ("cylinder-tall-thin", -0.349, 0.115, 0.0)])  # fmt: skip
    settled = call(bus, SIM, {"op": "state"})["sim_time"]
    before = call(bus, PER, {"op": "snapshot", "min_sim_time": settled}, timeout=60)["objects"]
    assert len([o for o in before if o["presence"] > 0]) == 3, before
    tall = nearest(before, (-0.349, 0.115))
    act = call(bus, SIM, {"op": "act", "behavior": "push-forward", "object": spawned[2]["id"]},
               timeout=60)  # fmt: skip
    assert act["effect"] == "knocked", act["effect"]
    moved = call(bus, SIM, {"op": "settle", "max_time": 2.0})["sim_time"]
    after = call(bus, PER, {"op": "snapshot", "min_sim_time": moved}, timeout=60)["objects"]
    lying = next(o for o in after if o["id"] == tall["id"])
    assert lying["presence"] == 1.0, after  # the same track, seen
    assert lying["box"][6] < 0.5 * tall["box"][6]  # lower than it stood


def test_bad_requests_and_no_calibration(bus, stack):
    with pytest.raises(RpcError) as info:
        call(bus, PER, {"op": "snapshot", "frames": 0})
    assert info.value.field == "frames"
    with pytest.raises(RpcError) as info:  # nothing calibrated yet in this fresh data folder
        call(bus, PER, {"op": "snapshot"}, timeout=60)
    assert info.value.code == "not_ready"


def test_an_id_survives_the_hand_passing_in_front(bus, stack):
    call(bus, CAL, {"op": "calibrate"}, timeout=120)
    place(bus, [("box-cube", -0.28, 0.12, 0.0)])
    settled = call(bus, SIM, {"op": "state"})["sim_time"]  # a frame that shows the box
    first = call(bus, PER, {"op": "snapshot", "min_sim_time": settled}, timeout=60)["objects"]
    box_id = nearest(first, (-0.28, 0.12))["id"]
    # the right hand above the table between the camera (x = -1.0) and the box, then away
    call(bus, SIM, {"op": "reach", "hand": "r", "x": -0.40, "y": 0.12, "z": 0.07})
    during = call(bus, PER, {"op": "snapshot"}, timeout=60)["objects"]
    # away: raised high beside the body (above what perception takes for an object)
    call(bus, SIM, {"op": "reach", "hand": "r", "x": -0.15, "y": 0.30, "z": 0.25})
    moved = call(bus, SIM, {"op": "state"})["sim_time"]
    after = call(bus, PER, {"op": "snapshot", "min_sim_time": moved}, timeout=60)["objects"]
    ids_after = {o["id"]: o for o in after}
    assert ids_after[box_id]["presence"] == 1.0
    assert abs(ids_after[box_id]["box"][1] - 0.12) < 0.01
    assert all(o["presence"] == 0.0 or o["id"] == box_id for o in after), (during, after)


def renders(bus) -> int:
    from bus_schema.vision import KinectInfo
    from services.common.client import get_latched

    return get_latched(bus, "icub/kinect/info", KinectInfo).renders


def test_an_unwatched_stack_renders_only_what_snapshots_grab(bus, stack):
    """Lazy all the way down: with nobody on the objects stream, perception drops its depth
    subscription and the Kinect renders no stream frames; a subscriber brings both back."""
    call(bus, CAL, {"op": "calibrate"}, timeout=120)
    place(bus, SCENE[:1])
    # perception's poll notices the objects stream has no listener and drops its depth
    # subscription: the Kinect's render count stops (waited for, however busy the machine)
    idle, deadline = renders(bus), time.monotonic() + 30
    while time.monotonic() < deadline:
        time.sleep(0.5)
        now = renders(bus)
        if now == idle:
            break
        idle = now
    time.sleep(1.5)
    assert renders(bus) == idle  # and stays stopped: no stream frames rendered
    call(bus, PER, {"op": "snapshot", "frames": 1})
    assert renders(bus) == idle + 1  # a snapshot grabs (and renders) exactly one frame
    got = []
    sub = bus.declare_subscriber("icub/perception/objects", lambda s: got.append(s))
    try:
        deadline = time.monotonic() + 10
        while not got and time.monotonic() < deadline:
            time.sleep(0.1)
    finally:
        sub.undeclare()
    assert got, "subscribing to the objects brought the stream back"


def mapped_libraries(pid: int) -> str:
    with open(f"/proc/{pid}/maps") as maps:
        return maps.read()


@pytest.mark.skipif(
    allocator.jemalloc_library() is None,
    reason="libjemalloc2 is not installed (scripts/setup.sh installs it)",
)
def test_perception_runs_under_jemalloc_when_asked(bus, start_service):
    """``AFFORD_ALLOCATOR=jemalloc``: the frame service re-executes itself with jemalloc
    preloaded (services/allocator.py), and ``stats`` counts jemalloc's heap; by default it
    keeps glibc's malloc, tuned."""
    proc = start_service(
        "services.perception", "perception", timeout=60, AFFORD_ALLOCATOR="jemalloc"
    )
    assert "libjemalloc" in mapped_libraries(proc.pid)  # the same pid: exec, not a child
    stats = call(bus, PER, {"op": "stats"})
    assert stats["heap_mb"] > 1 and stats["heap_free_mb"] >= 0  # jemalloc's own count
    assert "allocator: jemalloc" in proc.text()
    other = start_service("services.perception", "perception", instance="2", timeout=60)
    assert "libjemalloc" not in mapped_libraries(other.pid)
    assert "allocator: glibc (tuned" in other.text()
    assert call(bus, "icub/perception/2/rpc", {"op": "stats"})["heap_mb"] > 1  # glibc's count
