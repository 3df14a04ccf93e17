"""Kinect emulator figures: the ray caster against pybullet's renderers (EGL, TinyRenderer):
stage times, memory, depth agreement and what perception makes of each; then the sustained
rate of depth frames over the bus.

    python benchmarks/bench_kinect.py [--frames 30] [--seconds 5] [--scenes 12]

Stages (a scene of the table, the robot and three objects): render (depth only for the ray
caster, whose colour image is made when asked), shade (its colour image), noise (the
Kinect v1 model with a cached lateral-jitter map, as the service uses), encode (MessagePack
of depth + RGB). Memory: the resident size of a fresh process holding one mirror that has
rendered, per renderer (a child process each). Agreement: on ``--scenes`` thesis-size
placements (one catalogue object each, the robot parked), the share of pixels both
renderers see whose depths are within 1 mm, with the ray caster's rays through each pixel's
centre as a GL rasteriser samples (the geometry check) and through (u, v) as the
intrinsics say (what the Kinect serves); and the perception features (the pipeline on the
noise-free depth) of the object in both. Then a real router, simulator and Kinect (asked
for 60 Hz) and a subscriber counting frames for ``--seconds``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import threading
import time
from pathlib import Path

import msgspec
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bus_schema import vision  # noqa: E402
from bus_schema.arrays import encode_array  # noqa: E402
from bus_schema.codec import encode  # noqa: E402
from bus_schema.sim import Scene, StateMsg  # noqa: E402
from services.kinect.mirror import GLMirror, Mirror, make_mirror  # noqa: E402
from services.kinect.model import EYE, TARGET, KinectModel, look_at  # noqa: E402
from services.kinect.raycast import Raycaster  # noqa: E402
from services.simulator.scene import scene_message, state_message  # noqa: E402
from sim.objects import load_catalogue  # noqa: E402
from sim.world import World  # noqa: E402

POSE = look_at(EYE, TARGET)


def scene_of(world: World) -> tuple[Scene, StateMsg]:
    """The scene description and state message a Kinect gets of ``world``."""
    return scene_message(world, "bench"), state_message(world, "bench")


def three_objects() -> tuple[Scene, StateMsg]:
    catalogue = load_catalogue()
    world = World(seed=0)
    for name, x, y in (
        ("box-cube", -0.3, 0.1),
        ("ball-large", -0.35, -0.15),
        ("cup-mug", -0.25, 0.0),
    ):
        world.spawn(catalogue[name], x, y)
    out = scene_of(world)
    world.close()
    return out


def stage_times(renderer: str, frames: int) -> dict[str, float]:
    scene, state = three_objects()
    model = KinectModel()
    mirror = make_mirror(model, renderer)
    mirror.rebuild(scene)
    mirror.update(state)
    rng = np.random.default_rng(0)
    jitters = [model.jitter_map(rng, (480, 640)) for _ in range(16)]  # as the service does
    info = vision.CameraInfo(
        fx=model.fx, fy=model.fy, cx=model.cx, cy=model.cy, width=640, height=480
    )
    times = {"render": [], "shade": [], "noise": [], "encode": []}
    for i in range(frames + 3):
        t0 = time.perf_counter()
        hits = mirror.cast(POSE)
        t1 = time.perf_counter()
        rgb = hits.rgb()
        t2 = time.perf_counter()
        depth_mm = model.apply(hits.depth, rng, jitters[i % 16])
        t3 = time.perf_counter()
        encode({"depth": encode_array(depth_mm), "info": info})
        encode({"rgb": encode_array(rgb), "info": info})
        t4 = time.perf_counter()
        if i >= 3:  # warm-up frames
            for name, dt in zip(times, (t1 - t0, t2 - t1, t3 - t2, t4 - t3), strict=True):
                times[name].append(dt)
    name = mirror.renderer_name
    mirror.close()
    return {"renderer": name, **{k: 1e3 * float(np.median(v)) for k, v in times.items()}}


def memory(renderer: str) -> float:
    """MiB resident in a fresh process that imported the Kinect service and rendered once."""
    code = "\n".join([
        "import sys, psutil",
        f"sys.path.insert(0, {str(ROOT)!r})",
        "import benchmarks.bench_kinect as b, services.kinect.service",
        "from services.kinect.mirror import make_mirror",
        "scene, state = b.three_objects()",
        f"m = make_mirror(b.KinectModel(), {renderer!r})",
        "m.rebuild(scene); m.update(state); m.cast(b.POSE).rgb()",
        "print(psutil.Process().memory_info().rss / 2**20)",
    ])  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def agreement(scenes: int) -> dict[str, float]:
    """Depth agreement and perception's features, ray caster vs EGL (see the docstring)."""
    from core.features import LAYOUT
    from services.perception.pipeline import PipelineSettings, detect
    from sim.placements import Placement

    catalogue = load_catalogue()
    doc = json.loads((ROOT / "sim" / "assets" / "placements.json").read_text())
    chosen = [Placement(**p) for p in doc["placements"]][:: max(1, 413 // scenes)][:scenes]
    model = KinectModel()
    gl, ray = GLMirror(model), Mirror(model)
    centred = Raycaster(model, offset=0.5)
    intrinsics = model  # the model is its own pinhole
    world = World(seed=0)
    within, within_centred, diffs = [], [], []
    for p in chosen:
        world.reset(0)
        world.spawn(catalogue[p.name], p.x, p.y, p.yaw)
        world.settle(1.0)
        scene, state = scene_of(world)
        for m in (gl, ray):
            m.rebuild(scene)
            m.update(state)
        _, reference = gl.render(POSE)
        depth = ray.cast(POSE).depth.astype(np.float64)
        shifted = centred.cast(POSE, ray.shapes()).depth.astype(np.float64)
        for ours, out in ((depth, within), (shifted, within_centred)):
            both = np.isfinite(reference) & np.isfinite(ours)
            out.append(float(np.mean(np.abs(reference[both] - ours[both]) < 0.001)))
        settings = PipelineSettings()
        found = [detect(np.where(np.isfinite(d), np.round(d * 1000), 0).astype(np.uint16),
                        intrinsics, POSE, settings)[0] for d in (reference, depth)]  # fmt: skip
        if len(found[0]) == len(found[1]) == 1:
            diffs.append(np.abs(found[0][0].features - found[1][0].features))
    world.close()
    gl.close()
    d = np.array(diffs)
    box = [LAYOUT.index(n) for n in ("pos_x", "pos_y", "pos_z", "dim_x", "dim_y", "dim_z")]
    return {
        "scenes": len(chosen),
        "within_1mm_centred": 100 * float(np.mean(within_centred)),
        "within_1mm": 100 * float(np.mean(within)),
        "objects_found_in_both": len(d),
        "box_max_mm": 1e3 * float(d[:, box].max()) if len(d) else float("nan"),
        "hist_median": float(np.median(d[:, :100])) if len(d) else float("nan"),
    }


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
    parser.add_argument("--scenes", type=int, default=12)
    args = parser.parse_args()
    for renderer in ("raycast", "egl", "tiny"):
        r = stage_times(renderer, args.frames)
        name = r["renderer"]
        for stage in ("render", "shade", "noise", "encode"):
            print(f"kinect_{name}_{stage} {r[stage]:.1f} ms")
        print(f"kinect_{name}_depth_frame {r['render'] + r['noise']:.1f} ms  (render + noise)")
        print(f"kinect_{name}_process_rss {memory(renderer):.0f} MiB")
    for key, value in agreement(args.scenes).items():
        print(f"kinect_raycast_vs_egl_{key} {value:.3g}")
    rate, lost = bus_rate(args.seconds)
    print(f"kinect_bus_depth_rate {rate:.1f} frames/s  (asked 60 Hz; {lost} lost by seq)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
