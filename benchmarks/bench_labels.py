"""How repeatable is the tutor's label? The ceiling on Table 4.1's accuracy.

    python benchmarks/bench_labels.py [--placements 60] [--seed 1]

For a seeded sample of the experiment's placements, every behavior is run twice in the
bare simulator (no Kinect): at the placement, and with the object moved 5 mm in x and -y
and turned 0.05 rad, about what perception's pose error is. A learner that sees the
object only through perception cannot do better, on average, than the share of
placements whose label survives that nudge. Prints that share per behavior, the label
counts, and the wall time.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sim.behaviors import BEHAVIORS  # noqa: E402
from sim.objects import load_catalogue  # noqa: E402
from sim.placements import placements  # noqa: E402
from sim.survey import interaction  # noqa: E402
from sim.world import World  # noqa: E402

NUDGE = (0.005, -0.005, 0.05)  # m, m, rad


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--placements", type=int, default=60)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    catalogue = load_catalogue()
    every = placements(catalogue, 0)
    rng = np.random.default_rng(args.seed)
    chosen = [every[k] for k in rng.choice(len(every), args.placements, replace=False)]
    world = World(seed=0)
    same = {b: 0 for b in BEHAVIORS}
    labels = {b: Counter() for b in BEHAVIORS}
    flips = Counter()
    started = time.perf_counter()
    for p in chosen:
        spec = catalogue[p.name]
        for behavior in BEHAVIORS:
            a, _, _ = interaction(world, spec, p.x, p.y, behavior, 0, p.yaw)
            dx, dy, dyaw = NUDGE
            b, _, _ = interaction(world, spec, p.x + dx, p.y + dy, behavior, 0, p.yaw + dyaw)
            same[behavior] += a == b
            labels[behavior][a] += 1
            if a != b:
                flips[(behavior, *sorted((a, b)))] += 1
    wall = time.perf_counter() - started
    world.close()
    for behavior in BEHAVIORS:
        share = 100 * same[behavior] / len(chosen)
        counts = " ".join(f"{k}:{v}" for k, v in labels[behavior].most_common())
        print(f"label_repeatability_{behavior} {share:.0f} % ({counts})")
    mean = 100 * sum(same.values()) / (len(chosen) * len(BEHAVIORS))
    print(f"label_repeatability_mean {mean:.0f} %")
    for (behavior, a, b), n in flips.most_common(8):
        print(f"flip {behavior} {a}<->{b} {n} placements")
    print(f"wall {wall:.0f} s for {2 * len(chosen) * len(BEHAVIORS)} interactions")
    return 0


if __name__ == "__main__":
    sys.exit(main())
