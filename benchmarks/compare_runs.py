"""Two main jobs' figures side by side, read from their data folders.

    python benchmarks/compare_runs.py DIR_A DIR_B [--names A B] [--json PATH]

Each folder is what ``AFFORD_DATA_DIR=DIR ./scripts/run`` leaves (``models/``: the
affordance service's evaluations, the concept service's records; ``novel.json``), read with
the contract's typed Structs (``Evaluation``, ``ConceptRecord``) as the services serve them.
Prints one line per figure, the two runs' values beside each other: the tutor's label counts,
Table 4.1 per behavior (mean over fold seeds, by object in brackets), the tool pushes, SOM
Type-0/I/II/III and the SVM baseline, the distances, the words and nouns of each model,
the novel objects' predicted effects; each figure the mean over the seeds the run made
(fold seeds for Table 4.1, the concept service's seeds for the rest). What
docs/results.md's table of the two engines is made from.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

import msgspec
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from afford.report import inputs  # noqa: E402
from bus_schema.affordance import Evaluation  # noqa: E402
from bus_schema.concept_results import ConceptRecord, WordFigure  # noqa: E402
from bus_schema.sim import BEHAVIORS, TOOL_BEHAVIORS  # noqa: E402
from services.common.models import load_group  # noqa: E402

LOG = logging.getLogger("compare_runs")


def figures(folder: Path) -> dict[str, str]:
    """Every figure of one run's data folder, by name, as printed."""
    models = folder / "models"
    if not models.is_dir():
        raise SystemExit(f"compare_runs: {folder} has no models/ folder (not a main job's data)")
    out: dict[str, str] = {}
    hand = load_group(models, "evaluation", Evaluation, LOG)
    by_object = load_group(models, "evaluation-object", Evaluation, LOG)
    tools = load_group(models, "evaluation-tools", Evaluation, LOG)
    if hand:
        for behavior, counts in hand[0].labels.items():
            total = sum(counts.values())
            out[f"labels {behavior}"] = " ".join(
                f"{k} {100 * v / total:.0f}"
                for k, v in sorted(counts.items(), key=lambda kv: -kv[1])
            )
    means = []
    for behavior in BEHAVIORS:
        avg = _mean(e.behaviors[behavior].avg for e in hand if behavior in e.behaviors)
        obj = _mean(e.behaviors[behavior].avg for e in by_object if behavior in e.behaviors)
        means.append(avg)
        out[f"Table 4.1 {behavior}"] = f"{avg:.1f} ({obj:.1f})"
    obj_mean = _mean(
        np.mean([e.behaviors[b].avg for b in BEHAVIORS if b in e.behaviors]) for e in by_object
    )
    out["Table 4.1 mean"] = f"{np.mean(means):.1f} ({obj_mean:.1f})"
    out["Table 4.1 fold seeds"] = str(len(hand))
    for behavior in TOOL_BEHAVIORS:
        out[f"tools {behavior}"] = (
            f"{_mean(e.behaviors[behavior].avg for e in tools if behavior in e.behaviors):.1f}"
        )
    concepts = load_group(models, "concept", ConceptRecord, LOG)
    out["concept seeds"] = str(len(concepts))
    learned = [c.learned for c in concepts]
    for kind in ("Type-0", "Type-I", "Type-II", "Type-III"):
        out[f"SOM {kind}"] = (
            f"{_mean(r.soms[kind].accuracy for r in learned if kind in r.soms):.1f}"
        )
    out["SVL"] = f"{_mean(r.svl.avg for r in learned):.1f}"
    for name in sorted({d for r in learned for d in r.distance_accuracy}):
        out[f"distance {name}"] = f"{_mean(r.distance_accuracy[name] for r in learned):.1f}"
    for key in sorted({k for r in learned for k in r.words}):
        got = [r.words[key] for r in learned if isinstance(r.words.get(key), WordFigure)]
        if got:
            out[f"words {key}"] = (
                f"{_mean(w.avg for w in got):.1f} ({_mean(w.by_object for w in got):.1f})"
            )
    novel = folder / "novel.json"
    if novel.exists():
        summary = inputs.read(novel, inputs.NovelFile).affordances
        commonest = "-" if summary.majority is None else summary.majority
        out["novel objects' effects predicted"] = (
            f"{summary.right} of {summary.total} (commonest {commonest})"
        )
    return out


def _mean(values) -> float:
    values = [float(v) for v in values]
    return float(np.mean(values)) if values else float("nan")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("a", type=Path)
    parser.add_argument("b", type=Path)
    parser.add_argument("--names", nargs=2, default=None, help="the two columns' headings")
    parser.add_argument("--json", type=Path, help="also write both runs' figures here")
    args = parser.parse_args()
    names = args.names or [args.a.name, args.b.name]
    fa, fb = figures(args.a), figures(args.b)
    width = max(len(k) for k in {**fa, **fb})
    cols = [
        max(len(n), *(len(v) for v in f.values())) for n, f in zip(names, (fa, fb), strict=True)
    ]
    print(f"{'figure':{width}s}  {names[0]:>{cols[0]}s}  {names[1]:>{cols[1]}s}")
    for key in dict.fromkeys([*fa, *fb]):
        print(f"{key:{width}s}  {fa.get(key, '-'):>{cols[0]}s}  {fb.get(key, '-'):>{cols[1]}s}")
    if args.json:
        args.json.write_bytes(msgspec.json.encode({names[0]: fa, names[1]: fb}) + b"\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
