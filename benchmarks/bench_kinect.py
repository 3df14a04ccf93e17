"""Kinect emulator figures: per-frame stage times for EGL and TinyRenderer, and the
sustained rate of depth + RGB frames over the bus.

    python benchmarks/bench_kinect.py [--frames 30] [--seconds 5]

Stages (one process, a scene of the table, the robot and three objects): render, noise
(the Kinect v1 model, with a cached lateral-jitter map as the service uses), encode
(MessagePack of depth + RGB). The service renders in one thread and adds noise, encodes
and publishes in another, so its rate is bounded by the slower of the two stages. Then a
real router, simulator and Kinect (asked for 60 Hz) and a subscriber counting frames for
``--seconds``.
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from pathlib import Path

import msgspec
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bus_schema import vision  # noqa: E402
from bus_schema.arrays import encode_array  # noqa: E402
from bus_schema.codec import encode  # noqa: E402
from services.kinect.mirror import Mirror  # noqa: E402
from services.kinect.model import KinectModel, look_at  # noqa: E402
from services.simulator.scene import scene_bodies  # noqa: E402
from sim.objects import load_catalogue  # noqa: E402
from sim.world import World  # noqa: E402


def stage_times(use_egl: bool, frames: int) -> dict[str, float]:
    catalogue = load_catalogue()
    world = World(seed=0)
    for name, x, y in (
        ("box-cube", -0.3, 0.1),
        ("ball-large", -0.35, -0.15),
        ("cup-mug", -0.25, 0.0),
    ):
        world.spawn(catalogue[name], x, y)
    scene = {"bodies": msgspec.to_builtins(scene_bodies(world))}
    world.close()
    model = KinectModel()
    mirror = Mirror(model, use_egl=use_egl)
    mirror.rebuild(scene)
    pose = look_at((-1.0, 0.0, 0.45), (-0.3, 0.0, -0.05))
    rng = np.random.default_rng(0)
    jitters = [model.jitter_map(rng, (480, 640)) for _ in range(16)]  # as the service does
    info = vision.CameraInfo(
        fx=model.fx, fy=model.fy, cx=model.cx, cy=model.cy, width=640, height=480
    )
    times = {"render": [], "noise": [], "encode": []}
    for i in range(frames + 3):
        t0 = time.perf_counter()
        rgb, depth = mirror.render(pose)
        t1 = time.perf_counter()
        depth_mm = model.apply(depth, rng, jitters[i % 16])
        t2 = time.perf_counter()
        encode({"depth": encode_array(depth_mm), "info": info})
        encode({"rgb": encode_array(rgb), "info": info})
        t3 = time.perf_counter()
        if i >= 3:  # warm-up frames
            times["render"].append(t1 - t0)
            times["noise"].append(t2 - t1)
            times["encode"].append(t3 - t2)
    name = mirror.renderer_name
    mirror.close()
    return {"renderer": name, **{k: 1e3 * float(np.median(v)) for k, v in times.items()}}


def bus_rate(seconds: float) -> tuple[float, int]:
    from services.common.bus import close_session, open_session
    from tests.procs import Proc, free_port, wait_tcp

    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    env = {
        "AFFORD_ROUTER": endpoint,
        "AFFORD_ROUTER_LISTEN": endpoint,
        "AFFORD_LOG_LEVEL": "WARNING",
    }
    procs = [Proc.module("services.router", env)]
    try:
        wait_tcp(port, 15)
        procs.append(Proc.module("services.simulator", env))
        procs.append(Proc.module("services.kinect", {**env, "AFFORD_RATE_HZ": "60"}))
        session = open_session(endpoint)
        seqs, lock = [], threading.Lock()

        def on_frame(sample):
            header = msgspec.msgpack.decode(sample.payload.to_bytes())["header"]
            with lock:
                seqs.append(header["seq"])

        sub = session.declare_subscriber("icub/kinect/depth", on_frame)
        deadline = time.monotonic() + 60
        while not seqs and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(1.0)
        with lock:
            start = len(seqs)
        time.sleep(seconds)
        with lock:
            got = seqs[start:]
        sub.undeclare()
        close_session(session, 2.0)
        lost = (got[-1] - got[0] + 1 - len(got)) if got else 0
        return len(got) / seconds, lost
    finally:
        for proc in reversed(procs):
            proc.terminate()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, default=30)
    parser.add_argument("--seconds", type=float, default=5.0)
    args = parser.parse_args()
    for use_egl in (True, False):
        r = stage_times(use_egl, args.frames)
        total = r["render"] + r["noise"] + r["encode"]
        print(f"kinect_{r['renderer']}_render {r['render']:.1f} ms")
        print(f"kinect_{r['renderer']}_noise {r['noise']:.1f} ms")
        print(f"kinect_{r['renderer']}_encode {r['encode']:.1f} ms")
        print(f"kinect_{r['renderer']}_frame {total:.1f} ms  (render, then noise + encode)")
        slowest = max(r["render"], r["noise"] + r["encode"])
        print(f"kinect_{r['renderer']}_pipelined_max {1e3 / slowest:.1f} frames/s  (two stages)")
    rate, lost = bus_rate(args.seconds)
    print(f"kinect_bus_depth_rate {rate:.1f} frames/s  (asked 60 Hz; {lost} lost by seq)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
