"""`afford record` and `afford replay` on the real services: Kinect frames and perception's
output recorded live; then the simulator and the Kinect are stopped, the frames replayed in
their place, and perception's output on the replayed frames is the live output, frame by
frame; and a recording larger than replay's memory bound is streamed."""

from __future__ import annotations

import os
import subprocess
import sys

import msgpack
import numpy as np
import pytest

from afford.record import read
from services.common.client import call
from tests.procs import REPO

pytestmark = pytest.mark.timeout(300)

SIM, CAL, PER = "icub/sim/rpc", "icub/calibration/rpc", "icub/perception/rpc"


def afford(router, *args: str, wait: bool = True):
    env = dict(os.environ, PYTHONPATH=str(REPO), **router.env)
    argv = [sys.executable, "-m", "afford.cli", *args]
    if not wait:
        return subprocess.Popen(
            argv, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
        )
    done = subprocess.run(argv, cwd=REPO, env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def objects_by_frame(path) -> dict[int, list[tuple]]:
    """frame seq -> the objects perception saw in it (box and features, sorted by place)."""
    _, messages = read(path)
    out = {}
    for m in messages:
        if m.key == "icub/perception/objects":
            message = msgpack.unpackb(m.data)
            seen = [(o["box"], o["features"]) for o in message["objects"] if o["presence"] > 0]
            out[message["frame_seq"]] = sorted(seen, key=lambda o: (o[0][0], o[0][1]))
    return out


def test_perception_on_replayed_frames_equals_the_live_output(router, bus, start_service, tmp_path):
    sim = start_service("services.simulator", "simulator", timeout=60)
    kinect = start_service("services.kinect", "kinect", timeout=60, AFFORD_RATE_HZ=5)
    start_service("services.calibration", "calibration", timeout=60, AFFORD_DATA_DIR=tmp_path)
    start_service("services.perception", "perception", timeout=60)
    assert call(bus, CAL, {"op": "calibrate"}, timeout=120)["rms"] < 0.01
    call(bus, SIM, {"op": "reset", "seed": 1})
    for name, x, y in (("box-cube", -0.30, 0.12), ("ball-tennis", -0.35, -0.10)):
        call(bus, SIM, {"op": "spawn", "name": name, "x": x, "y": y})
    call(bus, SIM, {"op": "settle", "max_time": 2.0})

    live = tmp_path / "live.mcap"
    out = afford(
        router,
        "record",
        "icub/kinect/depth",
        "icub/kinect/info",
        "icub/perception/objects",
        "-o",
        str(live),
        "--duration",
        "4",
    )
    assert f"wrote {live}" in out
    info, messages = read(live)
    assert {"version", "git_commit", "robot", "keys", "started"} <= set(info)
    keys = {m.key for m in messages}
    assert keys == {"icub/kinect/depth", "icub/kinect/info", "icub/perception/objects"}
    assert [m.kind for m in messages if m.key == "icub/kinect/info"] == ["queryable"]
    recorded = objects_by_frame(live)
    assert len(recorded) >= 8 and all(len(objs) == 2 for objs in recorded.values())

    for proc in (kinect, sim):  # no simulator, no Kinect: only the recording
        assert proc.terminate(10) == 0
    call(bus, PER, {"op": "reset_tracks"})
    replayed = tmp_path / "replayed.mcap"
    argv = ["record", "icub/perception/objects", "-o", str(replayed), "--duration", "9"]
    recorder = afford(router, *argv, wait=False)
    try:
        out = afford(router, "replay", str(live), "--replace", "kinect", "--speed", "1")
        assert "icub/kinect/depth" in out and "icub/perception/objects" not in out
        text, _ = recorder.communicate(timeout=60)
        assert recorder.returncode == 0, text
    finally:
        if recorder.poll() is None:
            recorder.kill()
    again = objects_by_frame(replayed)
    common = sorted(set(recorded) & set(again))
    assert len(common) >= 0.8 * len(recorded), (sorted(recorded), sorted(again))
    for seq in common:
        for (box, features), (box2, features2) in zip(recorded[seq], again[seq], strict=True):
            np.testing.assert_allclose(box2, box, rtol=0, atol=1e-9)
            np.testing.assert_allclose(features2, features, rtol=0, atol=1e-9)


def test_replay_streams_a_recording_larger_than_its_memory_bound(router, tmp_path):
    """400 MB of 1 MB frames: replay keeps one chunk at a time, not the file (it loaded
    every message before: its memory grew by the file's size)."""
    import psutil
    from mcap.writer import Writer

    path, frame, count = tmp_path / "big.mcap", 1 << 20, 400
    rng = np.random.default_rng(0)
    payload = rng.integers(0, 255, frame, dtype=np.uint8).tobytes()  # incompressible
    with open(path, "wb") as handle:
        writer = Writer(handle)
        writer.start(profile="afford", library="test")
        meta = {"kind": "publisher", "service": "kinect", "congestion": "drop"}
        channel = writer.register_channel("icub/kinect/depth", "msgpack", 0, meta)
        for k in range(count):
            writer.add_message(channel, k * 10**7, payload, k * 10**7, sequence=k)
        writer.finish()
    assert path.stat().st_size > count * frame
    replay = afford(router, "replay", str(path), "--speed", "0", wait=False)
    peak = 0
    try:
        proc = psutil.Process(replay.pid)
        while replay.poll() is None:
            try:
                peak = max(peak, proc.memory_info().rss)
            except psutil.NoSuchProcess:
                break
        out, _ = replay.communicate(timeout=120)
    finally:
        if replay.poll() is None:
            replay.kill()
    assert replay.returncode == 0, out
    assert f"replayed {count} messages" in out
    assert peak < 300 * 2**20, f"replay peaked at {peak / 2**20:.0f} MB for a 400 MB file"
