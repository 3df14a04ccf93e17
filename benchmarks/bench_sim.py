"""Simulator throughput: behaviors per second of wall time, one instance and two side by side.

    python benchmarks/bench_sim.py [--n 24]

Each instance is its own process (``spawn``) with its own pybullet world, running the same
cycle of the six behaviors on a small box (reset, spawn, settle, act). Prints
``name value unit`` lines and the two-instance speed-up.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def worker(n: int, out) -> None:
    from sim.behaviors import BEHAVIORS, act
    from sim.objects import load_catalogue
    from sim.world import World

    spec = load_catalogue()["box-cube"]
    world = World(seed=0)
    sim_time = 0.0
    started = time.perf_counter()
    for i in range(n):
        world.reset(0)
        oid = world.spawn(spec, -0.28, 0.10)
        world.settle(1.0)
        result = act(world, oid, BEHAVIORS[i % len(BEHAVIORS)])
        sim_time += result.duration
    out.put((n, time.perf_counter() - started, sim_time))
    world.close()


def run(instances: int, n: int) -> tuple[float, float]:
    ctx = mp.get_context("spawn")
    out = ctx.Queue()
    procs = [ctx.Process(target=worker, args=(n, out)) for _ in range(instances)]
    started = time.perf_counter()
    for p in procs:
        p.start()
    results = [out.get(timeout=600) for _ in procs]
    for p in procs:
        p.join()
    wall = time.perf_counter() - started
    done = sum(r[0] for r in results)
    behavior_wall = max(r[1] for r in results)
    sim_per_behavior = sum(r[2] for r in results) / done
    return done / behavior_wall, sim_per_behavior, wall


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--n", type=int, default=24, help="behaviors per instance")
    args = parser.parse_args()
    one, sim_one, _ = run(1, args.n)
    two, _, _ = run(2, args.n)
    print(f"sim_behavior_duration {sim_one:.2f} s of sim time per behavior")
    print(f"sim_1_instance {one:.2f} behaviors/s")
    print(f"sim_2_instances {two:.2f} behaviors/s")
    print(f"sim_2_vs_1 {two / one:.2f} x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
