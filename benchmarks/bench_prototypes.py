"""Table 4.2's effect prototypes from a run's store, with categories left out: which
categories make the four clusters lose their consistent change (issue 43's note).

    python benchmarks/bench_prototypes.py --data D [--run seed0-full] [--without knocked ...]

The prototypes are built as the concept learner builds them (``services.concept.prototypes``,
the effects scaled by ``services.concept.learn.Scale``), on the tutor's labels in place of the
verb map's categories (the map agrees with them on 99.9 % of a thesis-size run). Prints the
clusters' names and each moving effect's position string, once on every category and once
without those given, with the signs the physics dictates beside (x backward, y right).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from afford.report.verbs import PHYSICS_SIGNS  # noqa: E402
from services.affordance.store import ExperienceStore, default_path  # noqa: E402
from services.concept import prototypes  # noqa: E402
from services.concept.learn import Scale  # noqa: E402

#: effect -> (position index, the sign the physics dictates), the report's check
PHYSICS = {e: (i, sign) for e, column, i, sign in PHYSICS_SIGNS if column == "position_xyz"}


def strings(effects, labels, names, seed: int) -> tuple[list[str], dict[str, str]]:
    p = prototypes.build(effects, labels, names, "effect", seed=seed)
    pos = [names.index(n) for n in ("pos_x", "pos_y", "pos_z")]
    rows = {c: "".join(p.symbols[p.categories.index(c)][pos]) for c in p.categories}
    return p.cluster_symbols, rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, required=True, help="a data folder (afford run's)")
    parser.add_argument("--run", default="seed0-full")
    parser.add_argument("--without", nargs="+", default=["knocked"], help="categories left out")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    store = ExperienceStore(default_path(args.data))
    names = store.layout(args.run)
    items = [i for i in store.interactions(args.run, samples=False) if not i.truth.unseen]
    store.close()
    scale = Scale.of_run(items)
    effects = np.array([scale.effect(i.effect) for i in items])
    labels = np.array([i.label for i in items])
    left_out = f"without {', '.join(args.without)}"
    for tag, keep in (("every category", np.ones(len(labels), bool)),
                      (left_out, ~np.isin(labels, args.without))):  # fmt: skip
        clusters, rows = strings(effects[keep], labels[keep], names, args.seed)
        held = [rows[c][i] == sign for c, (i, sign) in PHYSICS.items() if c in rows]
        print(f"{tag}: clusters {' '.join(clusters)}; physics signs held {sum(held)}/{len(held)}")
        for c, (i, sign) in PHYSICS.items():
            if c in rows:
                print(f"  {c:14s} position {rows[c]} (physics: {sign} at {'xyz'[i]})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
