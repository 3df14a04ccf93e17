"""`afford record` and `afford replay` on the real services: Kinect frames and perception's
output recorded live; then the simulator and the Kinect are stopped, the frames replayed in
their place, and perception's output on the replayed frames is the live output, frame by
frame; and a recording larger than replay's memory bound is streamed."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time

import msgpack
import numpy as np
import pytest

from afford.bus.record import read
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
    bag = json.loads(afford(router, "bag", "info", str(live), "--json"))
    counts = {k: sum(m.key == k for m in messages) for k in keys}
    assert {k["key"]: k["count"] for k in bag["keys"]} == counts  # what was recorded
    assert bag["messages"] == len(messages) and bag["manifest"] == info and bag["summary"]
    times = [m.log_time for m in messages]
    assert bag["duration"] == pytest.approx((max(times) - min(times)) / 1e9)
    assert "icub/kinect/depth" in afford(router, "bag", "info", str(live))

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


def synthetic(path, keys=("icub/a/x", "icub/b/y"), count=100, step_ns=10**7):
    """A recording of ``count`` messages 10 ms apart on each key, seq in the payload."""
    from mcap.writer import Writer

    with open(path, "wb") as handle:
        writer = Writer(handle, chunk_size=1024)  # many chunks: a cut file keeps most
        writer.start(profile="afford", library="test")
        meta = {"kind": "publisher", "service": "test", "congestion": "block"}
        channels = [writer.register_channel(k, "msgpack", 0, meta) for k in keys]
        for i in range(count):
            for channel in channels:
                data = msgpack.packb({"i": i})
                writer.add_message(channel, i * step_ns, data, i * step_ns, sequence=i)
        writer.finish()


def test_replay_keys_start_loop_and_bag_info_of_a_cut_recording(router, bus, tmp_path):
    path = tmp_path / "two.mcap"
    synthetic(path)
    got: dict[str, list[int]] = {}
    lock = threading.Lock()

    def on_sample(sample):
        with lock:
            got.setdefault(str(sample.key_expr), []).append(
                msgpack.unpackb(sample.payload.to_bytes())["i"]
            )

    sub = bus.declare_subscriber("icub/**", on_sample)
    try:
        out = afford(router, "replay", str(path), "--speed", "0", "--keys", "icub/a/*")
        assert "replayed 100 messages" in out
        with lock:
            assert got == {"icub/a/x": list(range(100))}  # only the key asked for, in order
            got.clear()
        afford(router, "replay", str(path), "--speed", "0", "--start", "0.5")
        with lock:  # from 0.5 s in: messages 50..99 of each key
            assert got == {"icub/a/x": list(range(50, 100)), "icub/b/y": list(range(50, 100))}
            got.clear()
        looping = afford(router, "replay", str(path), "--keys", "icub/b/y", "--loop", wait=False)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:  # one second of messages per pass: wait for 3
            with lock:
                if len(got.get("icub/b/y", [])) >= 250:
                    break
            time.sleep(0.05)
        looping.send_signal(signal.SIGINT)
        text, _ = looping.communicate(timeout=30)
        assert looping.returncode == 0, text
        with lock:
            seen = got["icub/b/y"]
        assert seen[:200] == list(range(100)) * 2 and "icub/a/x" not in got  # again and again
    finally:
        sub.undeclare()

    info = json.loads(afford(router, "bag", "info", str(path), "--json"))
    assert [(k["key"], k["count"]) for k in info["keys"]] == [("icub/a/x", 100), ("icub/b/y", 100)]
    assert info["duration"] == pytest.approx(0.99) and info["keys"][0]["rate"] == pytest.approx(
        100 / 0.99
    )
    cut = tmp_path / "cut.mcap"  # the recorder killed: no summary, no footer
    whole = path.read_bytes()
    cut.write_bytes(whole[: int(0.6 * len(whole))])
    info = json.loads(afford(router, "bag", "info", str(cut), "--json"))
    assert info["summary"] is False and 50 < info["messages"] < 200, info  # to the cut
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not a recording")
    bad = subprocess.run(
        [sys.executable, "-m", "afford.cli", "bag", "info", str(junk)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert bad.returncode == 2 and "not a readable MCAP file" in bad.stderr
