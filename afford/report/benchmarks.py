"""The benchmarks' sections: names that stay put, the odd one out, plan success, each from
the JSON file its benchmark writes (``afford.report.inputs``), or the command that makes it."""

from __future__ import annotations

import html

from afford.report import inputs


def not_measured(report, title: str, benchmark: str) -> None:
    """A benchmark's section before it was run: the command that makes it."""
    report.section(
        title,
        f"<p>Not measured for this data folder: run <code>python benchmarks/{benchmark}</code> "
        "with the stack up.</p>",
    )


def names_kept(report) -> None:
    """How well names stay put while other objects are pushed (``benchmarks/bench_names.py
    --json data/names*.json``), one row per run."""
    paths = sorted(report.data.glob("names*.json"))
    title = "Names that stay put"
    if not paths:
        not_measured(report, title, "bench_names.py --json data/names.json")
        return
    rows = []
    for path in paths:
        doc = inputs.read(path, inputs.NamesKept)
        cells = [path.name, doc.command]
        for k in (doc.unmoved, doc.unmoved_description, doc.moved):
            cells.append(f"{k.kept}/{k.of} ({100 * k.kept / max(1, k.of):.1f} %)")
        cells.append(doc.measured)
        rows.append(cells)
    report.section(
        title,
        report.table(
            [
                "file",
                "command",
                "unmoved: same noun and adjectives",
                "unmoved: same description",
                "moved: same noun and adjectives",
                "measured",
            ],
            rows,
            "Five objects, 20 looks, another object pushed and put back between looks; per "
            "(object, look) its words compared with the look before (services/language/views.py)",
        ),  # fmt: skip
    )


def odd_one_out(report) -> None:
    """The odd-one-out game's benchmark runs (``benchmarks/bench_odd_one_out.py --json
    data/odd_one_out*.json``), one row per run, with the word models that named the objects
    and chance beside."""
    paths = sorted(report.data.glob("odd_one_out*.json"))
    title = "The odd one out (5.1)"
    if not paths:
        not_measured(report, title, "bench_odd_one_out.py --json data/odd_one_out.json")
        return
    rows, transcript = [], ""
    for path in paths:
        doc = inputs.read(path, inputs.OddOneOutRuns)
        naming = doc.naming
        said = f"{naming.get('noun', '?')} / {naming.get('adjective', '?')}"
        used = [f"{k[5:]} {v}" for k, v in naming.items() if k.startswith("used:")]
        cells = [path.name, said + (f" ({', '.join(used)})" if used else "")]
        for k in (doc.noun, doc.adjective, doc.all):
            cells.append(f"{k.right}/{k.scenes} ({100 * k.right / max(1, k.scenes):.0f} %)")
        cells.append(f"{100 * doc.all.chance:.0f} %")
        cells.append(doc.measured)
        rows.append(cells)
        transcript = transcript or doc.transcript
    head = ["run", "naming models", "odd by noun", "odd by adjective", "all", "chance",
            "measured"]  # fmt: skip
    parts = [
        "<p>Seeded scenes of 3-5 objects with one odd object by construction (by noun, or by "
        "one adjective pair with the others alike); the language service's "
        "<code>odd_one_out</code> names it from the learned words and affordances.</p>",
        report.table(head, rows, "Odd one out"),
    ]
    if transcript:
        parts.append(f"<pre>{html.escape(transcript)}</pre>")
    report.section(title, *parts)


def plan_success(report) -> None:
    """The planner's benchmark (``benchmarks/bench_plan_success.py --json
    data/plan_success.json``): reachable goals per distance and ablation, the uniform goals
    beside the oracle's count; a note on how to make it when it has not been run."""
    path = report.data / "plan_success.json"
    if not path.exists():
        not_measured(
            report,
            "Plan success (3.6, 4.4)",
            "bench_plan_success.py --goals 50 --uniform 20 --json data/plan_success.json",
        )
        return
    doc = inputs.read(path, inputs.PlanSuccess)

    def row(s: inputs.PlanRun) -> list:
        steps = "–" if s.steps is None else f"{s.steps:.2f}"
        replans = "–" if s.replans is None else f"{s.replans:.2f}"
        failures = ", ".join(f"{k} {v}" for k, v in s.failures.items()) or "–"
        return [
            s.name,
            f"{s.wins}/{s.n} ({100 * s.wins / s.n:.0f} %)",
            f"{100 * s.low:.0f}-{100 * s.high:.0f}",
            steps,
            replans,
            failures,
        ]

    head = ["run", "reached", "95 % Wilson", "steps / success", "re-plans / success", "failures"]
    parts = [
        f"<p>Measured {html.escape(doc.measured)}: "
        f"<code>{html.escape(doc.command)}</code>; success = the perceived final "
        f"position within {100 * doc.tolerance:.0f} cm of the goal on each axis. "
        "Reachable goals: each the end position of 1-3 random moves run in the simulator "
        "from one of the experiment's placements.</p>"
    ]
    if doc.reachable:
        parts.append(report.table(head, [row(s) for s in doc.reachable], "Reachable goals"))
    uniform = doc.uniform
    if uniform:
        rows = [row(s) + [f"{'–' if s.within_oracle is None else s.within_oracle} of "
                          f"{uniform.oracle}"] for s in uniform.runs]  # fmt: skip
        caption = (
            f"Uniform random goals ({uniform.n}): the oracle (every plan of up to 3 moves "
            f"in the simulator, true poses) reaches {uniform.oracle}"
        )
        parts.append(report.table([*head, "of the oracle's"], rows, caption))
    report.section("Plan success (3.6, 4.4)", *parts)
