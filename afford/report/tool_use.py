"""The report's section on pushes with a held tool (thesis 5.1's tool sentences).

From the tool run's evaluations (the affordance service's ``evaluations`` of kind
``tools``: ``afford learn`` makes them when a tool run was collected), the tool pushes' label
repeatability (``label_repeatability.json``'s ``tools``, ``bench_labels.py --tools``) and
the planner's far-object benchmark (``tool_plan.json``, ``afford demo --tools N``).
"""

from __future__ import annotations

import html

import numpy as np

from afford.report import inputs
from afford.report.html import mean_sd, table_html
from bus_schema.sim import TOOL_BEHAVIORS

TITLE = "Pushes with a held tool (5.1)"


def tool_pushes(report) -> None:
    evals = report.evaluations("tools")
    if not evals:
        report.section(
            TITLE,
            "<p>No tool run evaluated yet: <code>afford collect --tools</code>, then "
            "<code>afford learn</code>.</p>",
        )
        return
    grouped = report.evaluations("tools", by_object=True)
    ablation = report.evaluations("tools", selection="geometry")
    path = report.data / "label_repeatability.json"
    ceiling = inputs.read(path, inputs.LabelRepeatability).tools if path.exists() else None
    rows, bars = [], []
    for b in TOOL_BEHAVIORS:
        runs = [e.behaviors[b].avg for e in evals if b in e.behaviors]
        labels = evals[0].labels.get(b, {})
        total = sum(labels.values())
        if not runs or not total:
            rows.append([b, total, "–", "not evaluated", "–", "–", "–", "–"])
            continue
        chance = 100 * max(labels.values()) / total
        by_object = [e.behaviors[b].avg for e in grouped if b in e.behaviors]
        top = ", ".join(f"{k} {100 * v / total:.0f}" for k, v in
                        sorted(labels.items(), key=lambda kv: -kv[1]))  # fmt: skip
        cap = ceiling.repeatability.get(b) if ceiling else None
        pose = [e.behaviors[b].avg for e in ablation if b in e.behaviors]
        rows.append([b, total, top, mean_sd(runs), mean_sd(by_object), f"{chance:.1f}",
                     "–" if cap is None else f"{cap:.1f}", mean_sd(pose)])  # fmt: skip
        bars.append((b, float(np.mean(runs)), float(np.mean(by_object)) if by_object else 0.0,
                     chance, cap))  # fmt: skip
    seeds = ", ".join(str(e.seed) for e in evals)
    note = (
        f"ceiling: label repeatability of {ceiling.placements} of the tool run's "
        "placements nudged 5 mm and 0.05 rad (benchmarks/bench_labels.py --tools)"
        if ceiling
        else "ceiling: run benchmarks/bench_labels.py --tools --json data/label_repeatability.json"
    )
    parts = [
        "<p>Each interaction: an object at one of the experiment's placements and a tool "
        "(each catalogue box or cylinder the hand can hold by one end, in turn) standing at "
        "the table's right edge; the robot, handed the tool, pushes the object with it "
        "(<code>sim/tool.py</code>). The predictor (the thesis's SVM, its own beside the six "
        "behaviors') sees the object's and the tool's perceived features; chance is always "
        "guessing the commonest effect.</p>",
        table_html(
            [
                "tool push",
                "samples",
                "labels %",
                "avg %",
                "by object, avg %",
                "chance %",
                "ceiling %",
            ],
            rows,
            f"5-fold stratified CV, mean ± sd over fold seeds {seeds}; by object: folds "
            f"grouped by the pushed object; {note}",
        ),  # fmt: skip
    ]
    if bars:
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 3.2))
        x = np.arange(len(bars))
        for k, (name, offset) in enumerate(
            (("stratified", -0.3), ("by object", -0.1), ("chance", 0.1), ("ceiling", 0.3))
        ):
            values = [row[1 + k] if row[1 + k] is not None else 0.0 for row in bars]
            ax.bar(x + offset, values, 0.2, label=name)
        ax.set_xticks(x, [row[0] for row in bars])
        ax.set_ylabel("%")
        ax.set_ylim(0, 100)
        ax.legend(fontsize=7, loc="lower right")
        parts.append(report.figure(fig, "tool_pushes", "Tool-push effect prediction"))
    parts.append(_plan_part(report))
    report.section(TITLE, *parts)


def _plan_part(report) -> str:
    path = report.data / "tool_plan.json"
    if not path.exists():
        return (
            "<p>The planner with a tool on far objects: not measured for this data folder "
            "(<code>afford demo --tools 20</code> with the stack up).</p>"
        )
    doc = inputs.read(path, inputs.ToolPlanFigures)
    rows = [
        [s.name, f"{s.wins}/{s.n} ({100 * s.wins / s.n:.0f} %)",
         f"{100 * s.low:.0f}-{100 * s.high:.0f}",
         ", ".join(f"{k} {v}" for k, v in s.failures.items()) or "–"]
        for s in doc.summaries
    ]  # fmt: skip
    caption = (
        f"{doc.trials} objects at the table's far end (beyond the arms' reach), the goal "
        f"that each move left, or right (seed {doc.seed}), by the six behaviors only and "
        f"with the {html.escape(doc.tool)} offered; {doc.tool_steps} tool pushes among "
        "the steps (afford demo --tools)"
    )
    return table_html(["planner", "reached", "95 % Wilson", "failures"], rows, caption)
