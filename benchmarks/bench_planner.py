"""Planner cost: plan time for depth 1-5, and prototype vs exemplar distance cost.

    python benchmarks/bench_planner.py [--data DATA_DIR]

1. Plan time by depth: goals 1..5 pushes away (y offsets of 0.2 m each, behind a goal the
   search must chain that many effects to reach), on the learned prototypes and the
   affordance SVMs of DATA_DIR (the newest concept and affordance models) when there are
   any, else on a synthetic world of clean pushes. Beam 3, as the planner's default.
2. Distance cost as the data grow (thesis 4.6): seconds per categorisation with d_mm, d_pm
   (prototypes: O(N |E|)) and d_e (exemplars: O(N sum |E_j|)) for growing category sizes
   and feature counts (services.concept.costs).

Prints ``name value unit`` lines.
"""

from __future__ import annotations

import argparse
import glob
import pickle
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bus_schema.sim import EFFECTS  # noqa: E402
from services.concept.costs import measure  # noqa: E402
from services.planner import plan as planning  # noqa: E402


def synthetic():
    moves = {
        "moved-left": [0, -0.2],
        "moved-right": [0, 0.2],
        "moved-forward": [-0.2, 0],
        "pulled": [0.2, 0],
    }
    behavior = {
        "moved-left": "push-left",
        "moved-right": "push-right",
        "moved-forward": "push-forward",
        "pulled": "pull",
    }
    cats = list(moves)
    n = 133
    means = np.zeros((len(cats), n))
    for k, c in enumerate(cats):
        means[k, :2] = moves[c]
    variances = np.full(means.shape, 1e-4)
    variances[:, 10:60] = 0.3
    rng = np.random.default_rng(0)
    members = [
        m + rng.normal(0, np.sqrt(v), (200, n)) for m, v in zip(means, variances, strict=True)
    ]
    protos = planning.PlanPrototypes(cats, means, variances, variances < 0.01, members)

    def predict(_state):
        out = {}
        for c in cats:
            p = np.zeros(len(EFFECTS))
            p[EFFECTS.index(c)] = 0.9
            p[EFFECTS.index("no-change")] = 0.1
            out[behavior[c]] = p
        return out

    state = np.zeros(n)
    state[:2] = (-0.3, -0.5)
    return protos, predict, state, (0, 1), "synthetic"


def learned(data: Path):
    concepts = sorted(glob.glob(str(data / "models" / "concept-*.pkl")))
    affordances = sorted(glob.glob(str(data / "models" / "affordance-*.pkl")))
    if not concepts or not affordances:
        return None
    with open(concepts[-1], "rb") as handle:
        con = pickle.load(handle)
    with open(affordances[-1], "rb") as handle:
        aff = pickle.load(handle)
    p, span = con.effect_prototypes, con.scale.span
    protos = planning.PlanPrototypes(
        p.categories,
        p.means * span,
        p.variances * span**2,
        p.symbols != "*",
        [con.members[c] * span for c in p.categories],
    )

    def predict(state):
        return {b: m.probabilities(state)[0] for b, m in aff.items()}

    names = con.names
    state = con.scale.lo + con.scale.span * 0.5
    state[names.index("pos_x")], state[names.index("pos_y")] = -0.3, -0.5
    state[names.index("presence")] = 1.0
    return protos, predict, state, (names.index("pos_x"), names.index("pos_y")), "learned"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", default="data", help="data folder with models (default data)")
    args = parser.parse_args()
    world = learned(Path(args.data)) or synthetic()
    protos, predict, state, (ix, iy), source = world
    print(f"planner_models {source} -")
    for depth in range(1, 6):
        goal = planning.PlanGoal(
            np.array([ix, iy]),
            np.array([state[ix], state[iy] + 0.2 * depth]),
            tolerance=np.full(2, 0.06),
        )
        for distance in ("d_mm", "d_pm", "d_e"):
            started = time.perf_counter()
            result = planning.plan(
                state, goal, protos, predict, distance=distance, min_probability=0.05
            )
            wall = time.perf_counter() - started
            found = f"found in {len(result.steps)}" if result.found else "not found"
            print(
                f"plan_depth{depth}_{distance} {1e3 * wall:.1f} ms ({found}, "
                f"{result.expanded} nodes)"
            )
    rows = measure(
        protos.means,
        protos.variances,
        protos.consistent,
        members_per_category=(25, 100, 400, 1600),
        features=(33, 66, 133),
    )
    for r in rows:
        for kind in ("d_mm", "d_pm", "d_e"):
            print(f"categorise_{kind}_m{r['members']}_f{r['features']} {1e6 * r[kind]:.1f} us")
    small, big = rows[0], [r for r in rows if r["features"] == rows[0]["features"]][-1]
    for kind in ("d_mm", "d_pm", "d_e"):
        growth = big[kind] / small[kind]
        print(f"growth_{kind}_members_{small['members']}_to_{big['members']} {growth:.1f} x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
