"""Label counts over the whole catalogue: every object at one placement, all six behaviors.

    python -m sim.survey [--seed 0] [--x -0.28] [--y 0.10]

Prints, per behavior, how many interactions the tutor gave each of the 8 effect labels,
then the totals. Each interaction starts from a fresh world (reset with the seed).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter

from bus_schema.sim import BEHAVIORS, EFFECTS
from sim.interaction import perform
from sim.objects import load_catalogue
from sim.world import World


def interaction(
    world: World, spec, x: float, y: float, behavior: str, seed: int = 0, yaw: float = 0.0
):
    """Reset, place, settle, act, settle; return (tutor label, Result, displacement in m)."""
    world.reset(seed)
    oid = world.spawn(spec, x, y, yaw)
    world.settle(1.0)
    outcome = perform(world, oid, behavior)
    return outcome.label, outcome.result, outcome.moved


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--x", type=float, default=-0.28, help="placement x, m (robot frame)")
    parser.add_argument("--y", type=float, default=0.10, help="placement y, m")
    parser.add_argument(
        "--far-every",
        type=int,
        default=7,
        help="every Nth object is placed out of reach (x = -0.60); 0: none",
    )
    args = parser.parse_args()
    catalogue = load_catalogue()
    world = World(seed=args.seed)
    counts = {b: Counter() for b in BEHAVIORS}
    started = time.perf_counter()
    for k, spec in enumerate(catalogue[name] for name in sorted(catalogue)):
        far = args.far_every and k % args.far_every == args.far_every - 1
        for behavior in BEHAVIORS:
            x = -0.60 if far else args.x
            label, _, _ = interaction(world, spec, x, args.y, behavior, args.seed)
            counts[behavior][label] += 1
    wall = time.perf_counter() - started
    width = max(len(e) for e in EFFECTS)
    print(f"{'behavior':<13}" + " ".join(f"{e:>{width}}" for e in EFFECTS))
    for behavior in BEHAVIORS:
        print(f"{behavior:<13}" + " ".join(f"{counts[behavior][e]:>{width}}" for e in EFFECTS))
    total = sum(counts.values(), Counter())
    print(f"{'total':<13}" + " ".join(f"{total[e]:>{width}}" for e in EFFECTS))
    seen = sum(1 for e in EFFECTS if total[e])
    print(f"interactions {sum(total.values())}; labels seen {seen}/8; wall {wall:.1f} s")
    world.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
