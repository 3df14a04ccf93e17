"""Simulator throughput: whole interactions per second of wall time, one instance and two
side by side, over a spread of the thesis-size placements.

    python benchmarks/bench_sim.py [--every 14] [--engine pybullet|mujoco|both]

An interaction is what the experiment asks of a simulator (reset with the task's seed,
spawn the object at its placement, settle, the behavior and its tutor label, settle), on
every ``--every``-th task of the thesis-size set (413 placements x 6 behaviors, the seeds
``afford collect --full`` gives them: catalogue objects of every noun, within and beyond
reach). Each instance is its own process (``spawn``) with its own pybullet world running
the same tasks; the two instances' labels and final poses must be the same bit for bit
(printed). Prints ``name value unit`` lines: the rate of one instance, of two side by side,
the speed-up, and the physics steps taken and counted per interaction (free-space moves
count sim time without stepping). ``--engine`` picks the physics engine (``sim.engine``);
``both`` runs the same tasks on each, back to back, and prints MuJoCo's rate over
pybullet's and each simulator process's peak resident memory.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))


def tasks(every: int) -> list[tuple[str, float, float, float, str, int]]:
    """Every ``every``-th (object, x, y, yaw, behavior, seed) of the thesis-size run."""
    from bus_schema.sim import BEHAVIORS

    doc = json.loads((REPO / "sim" / "assets" / "placements.json").read_text())
    out = []
    for i, p in enumerate(doc["placements"]):
        for j, behavior in enumerate(BEHAVIORS):
            out.append((p["name"], p["x"], p["y"], p["yaw"], behavior, i * len(BEHAVIORS) + j))
    return out[::every]


def interact(world, catalogue, task: tuple):
    """One task as the experiment runs it: reset with its seed, spawn the object at its
    placement, settle, the behavior and the tutor's label. Returns (object id, Outcome)."""
    from sim.interaction import perform

    name, x, y, yaw, behavior, seed = task
    world.reset(seed)
    oid = world.spawn(catalogue[name], x, y, yaw)
    world.settle(2.0)
    return oid, perform(world, oid, behavior)


def worker(todo: list, out, engine: str) -> None:
    import resource

    from sim.objects import load_catalogue
    from sim.world import World

    catalogue = load_catalogue()
    world = World(seed=0, engine=engine)
    stepped = [0]
    step = world.step

    def counted(n: int = 1) -> None:
        stepped[0] += n
        step(n)

    world.step = counted
    finals, clock = [], world.steps
    started = time.perf_counter()
    for task in todo:
        oid, outcome = interact(world, catalogue, task)
        world.settle(2.0)
        finals.append((outcome.label, *world.pose(oid)[0].tolist(), *world.pose(oid)[1].tolist()))
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # MiB
    out.put((time.perf_counter() - started, finals, stepped[0], world.steps - clock, peak))
    world.close()


def run(instances: int, todo: list, engine: str = "pybullet") -> tuple:
    ctx = mp.get_context("spawn")
    out = ctx.Queue()
    procs = [ctx.Process(target=worker, args=(todo, out, engine)) for _ in range(instances)]
    for p in procs:
        p.start()
    results = [out.get(timeout=1800) for _ in procs]
    for p in procs:
        p.join()
    wall = max(r[0] for r in results)
    same = all(r[1] == results[0][1] for r in results)
    peak = max(r[4] for r in results)
    return instances * len(todo) / wall, same, results[0][2], results[0][3], peak


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--every", type=int, default=14, help="every N-th task of the 2,478")
    from bus_schema.sim import ENGINES

    parser.add_argument("--engine", choices=(*ENGINES, "both"), default="pybullet")
    args = parser.parse_args()
    todo = tasks(args.every)
    objects = len({t[0] for t in todo})
    print(f"sim_tasks {len(todo)} interactions ({objects} catalogue objects)")
    engines = ENGINES if args.engine == "both" else (args.engine,)
    rates, ok = {}, True
    for engine in engines:
        prefix = "sim" if len(engines) == 1 else f"sim_{engine}"
        one, _, stepped, counted, peak = run(1, todo, engine)
        two, same, _, _, _ = run(2, todo, engine)
        rates[engine] = one
        ok = ok and same
        print(f"{prefix}_1_instance {one:.2f} interactions/s")
        print(f"{prefix}_2_instances {two:.2f} interactions/s")
        print(f"{prefix}_2_vs_1 {two / one:.2f} x")
        print(f"{prefix}_steps_stepped {stepped / len(todo):.0f} steps/interaction")
        print(f"{prefix}_steps_counted {counted / len(todo):.0f} steps/interaction (sim time)")
        print(f"{prefix}_peak_rss {peak:.0f} MiB (one simulator process)")
        print(
            f"{prefix}_same_seed_same_poses {'yes' if same else 'NO'} (two instances, bit for bit)"
        )
    if len(rates) == 2:
        print(f"sim_mujoco_vs_pybullet {rates['mujoco'] / rates['pybullet']:.2f} x (one instance)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
