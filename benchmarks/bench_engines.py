"""Do the two engines label the same tasks alike? Agreement per behavior, and why not.

    python benchmarks/bench_engines.py [--every 1] [--json PATH]

Runs the same tasks of the thesis-size set (the shipped placements x the six behaviors,
every ``--every``-th, the seeds ``afford collect --full`` gives them: ``bench_sim.tasks``)
on the pybullet and the MuJoCo engine, one process each side by side, each task as the
experiment runs it (reset with the task's seed, spawn, settle, the behavior, the tutor's
label). Prints the share of tasks whose labels agree per behavior, the cross-engine
confusion matrix (rows pybullet, columns MuJoCo), the tasks the MuJoCo arm could not do
(no plan) where pybullet's could, and the wall time; ``--json`` writes them. A task the
MuJoCo arm cannot do counts against it.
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

from bench_sim import tasks  # noqa: E402

from bus_schema.sim import BEHAVIORS, EFFECTS  # noqa: E402


def label_all(todo: list, engine: str, out) -> None:
    from sim.interaction import perform
    from sim.objects import load_catalogue
    from sim.world import World

    catalogue = load_catalogue()
    world = World(seed=0, engine=engine)
    labels = []
    started = time.perf_counter()
    for name, x, y, yaw, behavior, seed in todo:
        world.reset(seed)
        oid = world.spawn(catalogue[name], x, y, yaw)
        world.settle(2.0)
        outcome = perform(world, oid, behavior)
        labels.append((outcome.label, outcome.result.hand if outcome.result.reached else ""))
    out.put((engine, time.perf_counter() - started, labels))
    world.close()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--every", type=int, default=1, help="every N-th task of the 2,478")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    args = parser.parse_args()
    todo = tasks(args.every)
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
    agree: dict[str, list[int]] = {b: [0, 0] for b in BEHAVIORS}
    confusion: Counter = Counter()
    undone = Counter()
    for task, (a, b) in zip(todo, zip(pb, mj, strict=True), strict=True):
        behavior = task[4]
        agree[behavior][0] += a[0] == b[0]
        agree[behavior][1] += 1
        confusion[(a[0], b[0])] += 1
        if a[1] and not b[1]:
            undone[behavior] += 1
    print(f"engines_tasks {len(todo)} (every {args.every}-th of the 2,478)")
    for engine, (wall, _) in results.items():
        print(f"engines_wall_{engine} {wall:.0f} s")
    for behavior, (same, total) in agree.items():
        print(f"engines_agree {behavior:12s} {100 * same / total:5.1f} % of {total}"
              f"  (MuJoCo arm did not reach: {undone[behavior]})")  # fmt: skip
    same = sum(s for s, _ in agree.values())
    print(f"engines_agree_all {100 * same / len(todo):.1f} %")
    used = [e for e in EFFECTS if any(e in k for k in confusion)]
    print("confusion (rows pybullet, columns mujoco):")
    print(" " * 14 + " ".join(f"{e[:9]:>9s}" for e in used))
    for a in used:
        print(f"{a:14s}" + " ".join(f"{confusion[(a, b)]:9d}" for b in used))
    if args.json:
        doc = {
            "tasks": len(todo),
            "every": args.every,
            "agree": {b: s / t for b, (s, t) in agree.items()},
            "confusion": [[a, b, n] for (a, b), n in sorted(confusion.items())],
            "not_reached_by_mujoco": dict(undone),
            "wall": {e: w for e, (w, _) in results.items()},
        }
        args.json.write_text(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
