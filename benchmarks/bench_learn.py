"""Concept learning, one seed, split by stage: where `afford learn`'s concept time goes.

    python benchmarks/bench_learn.py [--run RUN] [--seed 0]

Runs the concept service's whole pass (``services.concept.learn.learn``) in this process on
a run of the live stack (default: the newest), fetched over the bus from the affordance
service (``interactions``, in chunks, with the pose series), the A48/A8 of every instance
asked of it (``predict_many``), as the concept service does; prints the seconds of each
stage and the figures it learned, as ``name value unit`` lines. Needs the stack up
(`afford up`) with a collected run and trained affordance predictors (`afford collect`,
`afford learn`); no file of a service is opened.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from afford.stack.launcher import LauncherConfig  # noqa: E402
from bus_schema.errors import RpcError  # noqa: E402
from services.common.bus import close_session, open_session  # noqa: E402
from services.common.client import Client  # noqa: E402
from services.common.config import load_config  # noqa: E402
from services.common.experience import iter_run  # noqa: E402
from services.concept import learn as learner  # noqa: E402
from sim.objects import load_catalogue  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", default="")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    config = load_config(LauncherConfig, "launcher")
    session = open_session(config.router)
    try:
        return learn(Client(session, config.robot), args)
    except RpcError as exc:
        print(
            f"bench_learn: {exc} (is the stack up, a run collected and learned?)", file=sys.stderr
        )
        return 1
    finally:
        close_session(session, config.close_timeout)


def learn(client: Client, args) -> int:
    run, names, fetched = iter_run(client.affordance, args.run, samples=True)
    items = list(fetched)
    calls = []

    def affordances(features: np.ndarray):
        started = time.perf_counter()
        rows = np.asarray(features, dtype=float).tolist()  # every row in one request
        reply = client.affordance.predict_many(features=rows, timeout=120)
        calls.append(time.perf_counter() - started)
        return np.array(reply.a48), np.array(reply.a8)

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
