"""Concept learning, one seed, split by stage: where `afford learn`'s concept time goes.

    python benchmarks/bench_learn.py [--data DATA_DIR] [--run RUN] [--seed 0]

Runs the concept service's whole pass (``services.concept.learn.learn``) in this process on
a stored run (default: the newest) with the newest affordance model of DATA_DIR as the
affordance predictor (as the service does over the bus, minus the bus), and prints the
seconds of each stage and the figures it learned, as ``name value unit`` lines. Needs a
collected run and a trained affordance model (`afford collect`, `afford learn`).
"""

from __future__ import annotations

import argparse
import json
import pickle
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from services.affordance.model import affordance_vectors  # noqa: E402
from services.affordance.store import ExperienceStore, default_path  # noqa: E402
from services.concept import learn as learner  # noqa: E402
from sim.objects import load_catalogue  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default="data")
    parser.add_argument("--run", default="")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    data = Path(args.data)
    metas = sorted((data / "models").glob("affordance-*.json"), key=lambda p: p.stat().st_mtime)
    if not metas or not default_path(data).exists():
        print(f"no store or affordance model under {data}: collect, learn", file=sys.stderr)
        return 1
    meta = json.loads(metas[-1].read_text())
    with open(data / "models" / meta["file"], "rb") as handle:
        models = pickle.load(handle)
    store = ExperienceStore(default_path(data))
    run = args.run or store.runs()[-1]
    names, items = store.layout(run), list(store.interactions(run))
    store.close()
    calls = []

    def affordances(features: np.ndarray):
        started = time.perf_counter()
        out = affordance_vectors(models, features)
        calls.append(time.perf_counter() - started)
        return out

    started = time.perf_counter()
    catalogue = {name: (e.shape, tuple(e.extents)) for name, e in load_catalogue().items()}
    model = learner.learn(items, names, affordances, seed=args.seed, catalogue=catalogue)
    total = time.perf_counter() - started
    print(f"run {run} {len(items)} interactions")
    for stage, seconds in model.seconds.items():
        print(f"learn_{stage} {seconds:.1f} s")
    print(f"learn_affordance_predictions {sum(calls):.1f} s ({len(calls)} requests)")
    print(f"learn_total {total:.1f} s")
    for kind, row in model.soms.items():
        extra = f" (language withheld {row['effect_only']:.1f} %)" if "effect_only" in row else ""
        print(f"som_{kind} {row['accuracy']:.1f} %{extra}")
    print(f"svl {model.svl['avg']:.1f} %")
    for kind, value in model.distance_accuracy.items():
        print(f"held_out_effects_{kind} {value:.1f} %")
    for key, row in model.word_accuracy.items():
        if "avg" in row:
            name = key.replace(":", "_")
            print(f"{name} {row['avg']:.1f} % (by object {row['by_object']:.1f} %)")
    for target, chosen in model.naming.items():
        print(f"naming_{target} {chosen['model']} (by object, chosen without the fold: "
              f"{chosen['held_out']:.1f} %)")  # fmt: skip
    for pair, row in model.relative_accuracy.items():
        for name, figures in row.items() if isinstance(row, dict) else ():
            print(
                f"relative_{pair}_{name} {figures['avg']:.1f} % (novel pairs "
                f"{figures['novel_pairs']:.1f} %)"
            )
    for behavior, pairs in model.adverb_accuracy.items():
        for pair, row in pairs.items() if isinstance(pairs, dict) else ():
            for source in ("A48", "S", "S-all"):
                if source in row:
                    figures = row[source]
                    print(
                        f"adverb_{behavior}_{pair}_{source} {figures['avg']:.1f} % (by object "
                        f"{figures['by_object']:.1f} %, chance {row['chance']:.1f} %)"
                    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
