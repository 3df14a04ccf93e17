"""Perception latency: ms per frame (p50/p99) with 1, 3 and 5 objects, and the stages.

    python benchmarks/bench_perception.py [--frames 40]

Frames are rendered and noised exactly as the Kinect service does (the table, the robot and
the objects, from the default camera pose); the pipeline runs on each with the true camera
pose as its transform. Stages: cloud (deprojection, crop, voxel grid), plane (RANSAC),
clusters (DBSCAN), normals, features (neighbours, curvatures, histograms).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # as the service runs (services/perception)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from services.kinect.mirror import Mirror  # noqa: E402
from services.kinect.model import KinectModel, look_at  # noqa: E402
from services.perception.pipeline import PipelineSettings, detect  # noqa: E402
from services.simulator.scene import scene_message  # noqa: E402
from sim.objects import load_catalogue  # noqa: E402
from sim.world import World  # noqa: E402

OBJECTS = [("box-cube", -0.30, 0.12, 0.3), ("ball-large", -0.35, -0.15, 0.0),
           ("cup-mug", -0.25, -0.02, 0.0), ("cylinder-pole", -0.42, 0.05, 0.0),
           ("box-flat", -0.45, -0.25, 0.8)]  # fmt: skip


def frames_of(n_objects: int, count: int):
    catalogue = load_catalogue()
    world = World(seed=0)
    for name, x, y, yaw in OBJECTS[:n_objects]:
        world.spawn(catalogue[name], x, y, yaw)
    world.settle(1.0)
    scene = scene_message(world, "bench")
    world.close()
    model = KinectModel()
    mirror = Mirror(model)
    mirror.rebuild(scene)
    pose = look_at((-1.0, 0.0, 0.45), (-0.3, 0.0, -0.05))
    _, depth = mirror.render(pose)
    mirror.close()
    rng = np.random.default_rng(0)
    jitters = [model.jitter_map(rng, depth.shape) for _ in range(8)]
    intrinsics = model  # the model is its own pinhole
    return [model.apply(depth, rng, jitters[i % 8]) for i in range(count)], intrinsics, pose


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, default=40)
    args = parser.parse_args()
    for n in (1, 3, 5):
        frames, intrinsics, pose = frames_of(n, args.frames + 5)
        totals, stages, found = [], {}, []
        for i, depth in enumerate(frames):
            started = time.perf_counter()
            detections, times = detect(depth, intrinsics, pose, PipelineSettings())
            if i < 5:
                continue  # warm-up
            totals.append(1e3 * (time.perf_counter() - started))
            found.append(len(detections))
            for name, ms in times.items():
                stages.setdefault(name, []).append(ms)
        print(f"perception_{n}_objects_p50 {np.percentile(totals, 50):.1f} ms")
        p99 = np.percentile(totals, 99)
        print(f"perception_{n}_objects_p99 {p99:.1f} ms  (found {np.median(found):.0f})")
        for name, values in stages.items():
            print(f"perception_{n}_objects_{name} {np.median(values):.1f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
