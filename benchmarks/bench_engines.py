"""Do the two engines label the same tasks alike? Agreement per behavior, and why not.

    python benchmarks/bench_engines.py [--every 1] [--behavior B ...] [--json PATH]
    python benchmarks/bench_engines.py --trace SEED [SEED ...]

Runs the same tasks of the thesis-size set (the shipped placements x the six behaviors,
every ``--every``-th, the seeds ``afford collect --full`` gives them: ``bench_sim.tasks``)
on the pybullet and the MuJoCo engine, one process each side by side, each task as the
experiment runs it (reset with the task's seed, spawn, settle, the behavior, the tutor's
label). Prints the share of tasks whose labels agree per behavior, the cross-engine
confusion matrix (rows pybullet, columns MuJoCo), the tasks the MuJoCo arm could not do
(no plan) where pybullet's could, every task whose labels differ (object, placement,
behavior, the two labels, the final tilt on each) and the wall time; ``--json`` writes
them. A task the MuJoCo arm cannot do counts against it. ``--behavior`` keeps only those
behaviors' tasks.

``--trace``: the tasks of those seeds (as the differ list names them) on each engine, one
line per task and engine: the label, the object's height, how high the pushing hand's
frame stood over the object's base when it first touched, the largest tilt the object
reached during the behavior (degrees) and whether the pads closed on it: what a
disagreement's cause is read from (docs/engines.md).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import sys
import time
from collections import Counter
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

from bench_sim import interact, tasks  # noqa: E402

from bus_schema.sim import BEHAVIORS, EFFECTS  # noqa: E402


def label_all(todo: list, engine: str, out) -> None:
    import numpy as np

    from sim.objects import load_catalogue
    from sim.tutor import up_axis_turn
    from sim.world import World

    catalogue = load_catalogue()
    world = World(seed=0, engine=engine)
    labels = []
    started = time.perf_counter()
    for task in todo:
        _, outcome = interact(world, catalogue, task)
        tilt = float(np.degrees(up_axis_turn(outcome.before[1], outcome.after[1])))
        labels.append((outcome.label, outcome.result.hand if outcome.result.reached else "",
                       round(tilt), outcome.result.closed_on_object))  # fmt: skip
    out.put((engine, time.perf_counter() - started, labels))
    world.close()


def trace(seeds: list[int]) -> None:
    """Each task of ``seeds`` on both engines, with what happened on the way (``--trace``)."""
    from sim.objects import load_catalogue
    from sim.world import World

    by_seed = {t[5]: t for t in tasks(1)}
    catalogue = load_catalogue()
    for engine in ("pybullet", "mujoco"):
        world = World(seed=0, engine=engine)
        for seed in seeds:
            label, height, touch, tilt, closed = watch(world, catalogue, by_seed[seed])
            name, behavior = by_seed[seed][0], by_seed[seed][4]
            print(f"trace {engine:8s} {seed:5d} {name:20s} {behavior:12s} {label:13s} "
                  f"height {height:.3f} m  hand over base at touch {touch:.3f} m  "
                  f"largest tilt {tilt:3.0f}  closed {closed}")  # fmt: skip
        world.close()


def watch(world, catalogue, task: tuple) -> tuple:
    """One task, every step watched: (label, the object's height, the pushing hand's frame
    over the object's base at the first touch, the largest tilt in degrees, pads closed)."""
    import numpy as np

    from sim.interaction import perform
    from sim.tutor import up_axis_turn

    name, x, y, yaw, behavior, seed = task
    world.reset(seed)
    oid = world.spawn(catalogue[name], x, y, yaw)
    world.settle(2.0)
    start = world.pose(oid)[1]
    low, high = world.aabb(oid)
    seen = {"tilt": 0.0, "touch": float("nan")}
    step = world.step

    def watched(n: int = 1) -> None:
        for _ in range(n):
            step(1)
            pos, orn = world.pose(oid)
            seen["tilt"] = max(seen["tilt"], float(np.degrees(up_axis_turn(start, orn))))
            if np.isnan(seen["touch"]) and world.robot_touches(oid):
                hands = [np.asarray(world.engine.link_pose(f"{s}_hand")[0]) for s in "lr"]
                hand = min(hands, key=lambda h: np.linalg.norm(h[:2] - pos[:2]))
                seen["touch"] = float(hand[2] - low[2])

    world.step = watched
    try:
        outcome = perform(world, oid, behavior)
    finally:
        world.step = step
    closed = outcome.result.closed_on_object
    return outcome.label, float(high[2] - low[2]), seen["touch"], seen["tilt"], closed


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--every", type=int, default=1, help="every N-th task of the 2,478")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    parser.add_argument("--behavior", action="append", choices=BEHAVIORS, help="only these")
    parser.add_argument("--trace", type=int, nargs="+", metavar="SEED", help="trace these tasks")
    args = parser.parse_args()
    if args.trace:
        trace(args.trace)
        return 0
    chosen = [t for t in tasks(1) if not args.behavior or t[4] in args.behavior]
    todo = chosen[:: args.every]
    ctx = mp.get_context("spawn")
    out = ctx.Queue()
    procs = [ctx.Process(target=label_all, args=(todo, e, out)) for e in ("pybullet", "mujoco")]
    for p in procs:
        p.start()
    results = {}
    for _ in procs:
        engine, wall, labels = out.get(timeout=3 * 3600)
        results[engine] = (wall, labels)
    for p in procs:
        p.join()
    pb, mj = results["pybullet"][1], results["mujoco"][1]
    agree: dict[str, list[int]] = {b: [0, 0] for b in {t[4] for t in todo}}
    confusion: Counter = Counter()
    undone = Counter()
    differ = []
    for task, (a, b) in zip(todo, zip(pb, mj, strict=True), strict=True):
        behavior = task[4]
        agree[behavior][0] += a[0] == b[0]
        agree[behavior][1] += 1
        confusion[(a[0], b[0])] += 1
        if a[1] and not b[1]:
            undone[behavior] += 1
        if a[0] != b[0]:
            differ.append({"object": task[0], "seed": task[5], "behavior": behavior,
                           "pybullet": a[0], "mujoco": b[0], "tilt": [a[2], b[2]],
                           "closed": [a[3], b[3]]})  # fmt: skip
    print(f"engines_tasks {len(todo)} (every {args.every}-th of {len(chosen)})")
    for engine, (wall, _) in results.items():
        print(f"engines_wall_{engine} {wall:.0f} s")
    for behavior, (same, total) in sorted(agree.items(), key=lambda kv: BEHAVIORS.index(kv[0])):
        print(f"engines_agree {behavior:12s} {100 * same / total:5.1f} % of {total}"
              f"  (MuJoCo arm did not reach: {undone[behavior]})")  # fmt: skip
    same = sum(s for s, _ in agree.values())
    print(f"engines_agree_all {100 * same / len(todo):.1f} %")
    used = [e for e in EFFECTS if any(e in k for k in confusion)]
    print("confusion (rows pybullet, columns mujoco):")
    print(" " * 14 + " ".join(f"{e[:9]:>9s}" for e in used))
    for a in used:
        print(f"{a:14s}" + " ".join(f"{confusion[(a, b)]:9d}" for b in used))
    print("differ (object, task seed, behavior: pybullet -> mujoco, final tilt in degrees):")
    for d in differ:
        print(
            f"  {d['object']:20s} {d['seed']:5d} {d['behavior']:12s} {d['pybullet']} -> "
            f"{d['mujoco']}  tilt {d['tilt'][0]} / {d['tilt'][1]}  closed {d['closed']}"
        )
    if args.json:
        doc = {
            "tasks": len(todo),
            "every": args.every,
            "agree": {b: s / t for b, (s, t) in agree.items()},
            "confusion": [[a, b, n] for (a, b), n in sorted(confusion.items())],
            "not_reached_by_mujoco": dict(undone),
            "wall": {e: w for e, (w, _) in results.items()},
            "differ": differ,
        }
        args.json.write_text(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
