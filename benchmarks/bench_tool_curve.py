"""The tool pushes' learning curve: accuracy against the number of pushes, with and without the
relations (``core.tool_relations``).

    python benchmarks/bench_tool_curve.py --data-dir DIR --run RUN [--sizes 105,210,315,413]
                                          [--seeds 3] [--json PATH]

Reads a stored tool run (``afford collect --tools``) from a copy of ``DIR/experience.sqlite``
(sqlite's backup: safe while a stack runs), and for each size N (per tool push) takes a
seeded stratified sample of N of its pushes and cross-validates (5 stratified folds, the
affordance service's learner: ReliefF, the keep count, C and gamma chosen inside each training
fold) on the full row (object, tool, relations) and on the two perceived vectors alone (the
halves, the layout before the relations). Prints per push and size the mean over ``--seeds``
fold seeds of the accuracy and the balanced accuracy (the mean of the per-effect recalls),
the commonest effect's share beside; at the run's full size the same with folds grouped by
object and by tool. Nothing here picks a feature or a threshold: it only measures.
``--json data/tool_curve.json`` puts the curve on the report's tool page.
"""

from __future__ import annotations

import argparse
import sqlite3
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import msgspec
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from afford.report import inputs  # noqa: E402
from core.features import SIZE  # noqa: E402
from services.affordance import model  # noqa: E402
from services.affordance.evaluation import balanced_accuracy  # noqa: E402
from services.affordance.predictors import training_data  # noqa: E402
from services.affordance.store import ExperienceStore  # noqa: E402


def load(data_dir: Path, run: str) -> dict:
    """The run's training data (``training_data``), read from a consistent copy."""
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / "experience.sqlite"
        source = sqlite3.connect(f"file:{data_dir / 'experience.sqlite'}?mode=ro", uri=True)
        with sqlite3.connect(copy) as target:
            source.backup(target)
        source.close()
        store = ExperienceStore(copy)
        try:
            if run not in store.runs():
                raise SystemExit(f"no run {run!r} in {data_dir}; runs: {store.runs()}")
            data, _ = training_data(store.interactions(run))
        finally:
            store.close()
    return data


def score(x, y, seed: int, groups=None) -> tuple[float, float]:
    """(accuracy, balanced accuracy) in % of one 5-fold cross-validation."""
    predicted: list[str] = []
    model.cross_validate(x, y, 5, seed, predictions=predicted, groups=groups)
    return 100 * float(np.mean(np.array(predicted) == y)), balanced_accuracy(y, predicted)


def sample(y: np.ndarray, n: int, seed: int) -> np.ndarray:
    """``n`` indices of ``y``, stratified (each effect in proportion), seeded."""
    if n >= len(y):
        return np.arange(len(y))
    rng = np.random.default_rng(seed)
    out = []
    for label, count in Counter(y).items():
        where = np.flatnonzero(y == label)
        out += list(rng.choice(where, max(1, round(n * count / len(y))), replace=False))
    return np.sort(np.array(out[:n]))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data-dir", type=Path, required=True)
    parser.add_argument("--run", required=True, help="a tool run (its name ends -tools)")
    parser.add_argument("--sizes", default="105,210,315,413", help="pushes per tool push")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    started = time.perf_counter()
    data = load(args.data_dir, args.run)
    out: dict = {"run": args.run, "behaviors": {}}
    for behavior, (x, y, objects, tools) in data.items():
        common = 100 * Counter(y).most_common(1)[0][1] / len(y)
        rows = out["behaviors"][behavior] = {"pushes": len(y), "common": common, "curve": []}
        print(f"{behavior}: {len(y)} pushes, commonest effect {common:.1f} %", flush=True)
        for n in [s for s in sizes if s < len(y)] + [len(y)]:
            cell = {"n": n}
            for name, columns in (("relations", slice(None)), ("halves", slice(0, 2 * SIZE))):
                runs = []
                for seed in range(args.seeds):
                    k = sample(y, n, seed)
                    runs.append(score(x[k][:, columns], y[k], seed))
                cell[name] = np.mean(runs, axis=0).round(1).tolist()
            rows["curve"].append(cell)
            print(f"  {n:4d} pushes: relations {cell['relations'][0]:5.1f} % "
                  f"(balanced {cell['relations'][1]:5.1f}), halves {cell['halves'][0]:5.1f} % "
                  f"(balanced {cell['halves'][1]:5.1f})", flush=True)  # fmt: skip
        for name, groups in (("by_object", objects), ("by_tool", tools)):
            rows[name] = score(x, y, 0, groups)[0]
        print(f"  held out (fold seed 0): by object {rows['by_object']:.1f} %, "
              f"by tool {rows['by_tool']:.1f} %", flush=True)  # fmt: skip
    out["seconds"] = time.perf_counter() - started
    print(f"{out['seconds']:.0f} s")
    if args.json:  # the report reads it (afford.report.inputs.ToolCurve: checked on write)
        doc = msgspec.convert(out, inputs.ToolCurve)
        args.json.write_bytes(msgspec.json.encode(doc))
    return 0


if __name__ == "__main__":
    sys.exit(main())
