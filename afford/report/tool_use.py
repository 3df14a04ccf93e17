"""The report's section on pushes with a held tool (thesis 5.1's tool sentences).

From the tool run's evaluations (the affordance service's ``evaluations`` of kind
``tools``: ``afford learn`` makes them when a tool run was collected), the relations its
predictor kept (``info(tools)``), the tool pushes' label repeatability
(``label_repeatability.json``'s ``tools``, ``bench_labels.py --tools``), the learning curve
(``tool_curve.json``, ``bench_tool_curve.py``), the planner's far-object benchmark
(``tool_plan.json``, ``afford demo --tools N``) and the hooks' pulls of far objects
(``tool_pull.json``, ``bench_tool_pull.py``).
"""

from __future__ import annotations

import html
from collections import Counter

import numpy as np

from afford.report import inputs
from afford.report.html import mean_sd, table_html
from bus_schema.errors import RpcError
from bus_schema.sim import TOOL_BEHAVIORS
from core import tool_relations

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
    by_tool = report.evaluations("tools", by_tool=True)
    ablation = report.evaluations("tools", selection="geometry")
    path = report.data / "label_repeatability.json"
    ceiling = inputs.read(path, inputs.LabelRepeatability).tools if path.exists() else None
    rows, bars = [], []
    for b in TOOL_BEHAVIORS:
        runs = [e.behaviors[b].avg for e in evals if b in e.behaviors]
        labels = evals[0].labels.get(b, {})
        total = sum(labels.values())
        if not runs or not total:
            rows.append([b, total, "–", "not evaluated", *["–"] * 6])
            continue
        chance = 100 * max(labels.values()) / total

        def avg(group, b=b) -> list[float]:
            return [e.behaviors[b].avg for e in group if b in e.behaviors]

        top = ", ".join(f"{k} {100 * v / total:.0f}" for k, v in
                        sorted(labels.items(), key=lambda kv: -kv[1]))  # fmt: skip
        cap = ceiling.repeatability.get(b) if ceiling else None
        balanced = [e.behaviors[b].balanced for e in evals if b in e.behaviors]
        rows.append([b, total, top, mean_sd(runs), mean_sd(balanced), mean_sd(avg(grouped)),
                     mean_sd(avg(by_tool)), f"{chance:.1f}",
                     "–" if cap is None else f"{cap:.1f}", mean_sd(avg(ablation))])  # fmt: skip
        held = avg(grouped)
        bars.append((b, float(np.mean(runs)), float(np.mean(held)) if held else 0.0,
                     chance, cap))  # fmt: skip
    seeds = ", ".join(str(e.seed) for e in evals)
    note = (
        f"ceiling: label repeatability of {ceiling.placements} of the tool run's "
        "placements nudged 5 mm and 0.05 rad (benchmarks/bench_labels.py --tools)"
        if ceiling
        else "ceiling: run benchmarks/bench_labels.py --tools --json data/label_repeatability.json"
    )
    headers = ["tool push", "samples", "labels %", "avg %", "balanced %", "by object %",
               "by tool %", "chance %", "ceiling %", "box + relations %"]  # fmt: skip
    parts = [
        "<p>Each interaction: an object at one of the uniform placements (near, at and beyond "
        "a tool's reach on both sides) and a tool (each catalogue box or cylinder the hand can "
        "hold by one end, in turn) standing at the table's right edge; the robot, handed the "
        "tool, pushes the object with it (<code>sim/tool.py</code>); and, once per placement, "
        "a pull with one of the two hooks in turn (an L of two bars, not among the thesis's "
        "35: <code>sim/hook.py</code>) lying on the table's other side. The predictor (the "
        "thesis's SVM, its own beside the six behaviors') sees the object's and the tool's "
        "perceived features and their relations (<code>core/tool_relations.py</code>: the "
        "tool's reach, the tip past the object, how far inside each hand's reach the push "
        "starts by the robot's body schema, ...); chance is always guessing the commonest "
        "effect; balanced: the mean of the per-effect recalls.</p>",
        table_html(
            headers,
            rows,
            f"5-fold stratified CV, mean ± sd over fold seeds {seeds}; by object / by tool: "
            "folds grouped by the pushed object / the tool held; box + relations: the ablation "
            f"on the object's box and the relations alone; {note}",
        ),
        _kept_part(report),
    ]
    if bars:
        parts.append(_bars_part(report, bars))
    parts += [_curve_part(report), _plan_part(report), _pull_part(report)]
    report.section(TITLE, *parts)


def _bars_part(report, bars: list[tuple]) -> str:
    """Per tool push: stratified, by object, chance and the ceiling, as bars."""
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
    return report.figure(fig, "tool_pushes", "Tool-push effect prediction")


def _kept_part(report) -> str:
    """The relations each tool push's served predictor kept (ReliefF and the inner folds)."""
    try:
        info = report.client.affordance.info(tools=True, timeout=30)
    except RpcError as exc:  # no tool predictor served: the page says why
        return f"<p>The relations kept: not known ({html.escape(str(exc))}).</p>"
    names = tool_relations.layout()
    rows = []
    for b, row in info.behaviors.items():
        kept = [names[k] for k in row.selected if names[k] in tool_relations.RELATIONS]
        rows.append([b, len(row.selected), len(kept),
                     ", ".join(k.removeprefix("rel.") for k in kept) or "–"])  # fmt: skip
    caption = f"the tool predictor {html.escape(info.model)}: features kept, relations among them"
    return table_html(["tool push", "features kept", "relations", "which"], rows, caption)


def _curve_part(report) -> str:
    path = report.data / "tool_curve.json"
    if not path.exists():
        return (
            "<p>The learning curve: not measured for this data folder (<code>python "
            "benchmarks/bench_tool_curve.py --data-dir data --run seed0-full-tools --json "
            "data/tool_curve.json</code>).</p>"
        )
    doc = inputs.read(path, inputs.ToolCurve)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.2))
    for b, row in doc.behaviors.items():
        n = [p.n for p in row.curve]
        (line,) = ax.plot(n, [p.relations[0] for p in row.curve], marker="o", label=b)
        ax.plot(n, [p.halves[0] for p in row.curve], ls="--", color=line.get_color())
        ax.axhline(row.common, ls=":", lw=0.8, color=line.get_color())
    ax.set_xlabel("pushes per tool push")
    ax.set_ylabel("accuracy %")
    ax.legend(fontsize=7, loc="lower right")
    caption = (
        f"Learning curve on {html.escape(doc.run)}: with the relations (solid), the two "
        "perceived vectors alone (dashed), the commonest effect (dotted)"
    )
    return report.figure(fig, "tool_curve", caption)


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
        f"that each move left, or right (seed {doc.seed}), by the six behaviors only, "
        f"with the {html.escape(doc.tool)} offered and (where measured) with the robot "
        "choosing what to hold among the objects on the table (the pole and a long box); "
        f"{doc.tool_steps} tool pushes among the steps with the pole (afford demo --tools)"
    )
    return table_html(["planner", "reached", "95 % Wilson", "failures"], rows, caption)


def _pull_part(report) -> str:
    path = report.data / "tool_pull.json"
    if not path.exists():
        return (
            "<p>The hooks' pulls of far objects: not measured for this data folder (<code>python "
            "benchmarks/bench_tool_pull.py --seed 1 --json data/tool_pull.json</code>).</p>"
        )
    doc = inputs.read(path, inputs.ToolPull)
    rows = []
    for name, f in doc.figures.items():
        why = Counter(
            r.label if r.planned else r.reason.split(":")[0]
            for r in doc.rows.get(name, []) if not r.within
        )  # fmt: skip
        rows.append([name, f"{f.within}/{f.tries} ({100 * f.within / max(1, f.tries):.0f} %)",
                     f"{100 * f.wilson[0]:.0f}-{100 * f.wilson[1]:.0f}", f.planned,
                     ", ".join(f"{k} {v}" for k, v in why.most_common()) or "–"])  # fmt: skip
    caption = (
        f"One tool-pull on each uniform placement (seed {doc.seed}) that no hand behavior "
        f"reaches, {html.escape(doc.engine)}: brought within the hand's reach, upright, by "
        "each hook, and by the first hook whose own dry-run plan reaches (either); the misses "
        "by label (planned) or by the plan's reason"
    )
    return table_html(["hook", "within reach", "95 % Wilson", "planned", "misses"], rows, caption)
