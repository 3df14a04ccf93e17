"""The report's verb-concept sections (thesis 4.2-4.3, 3.5): the SOM types and SVL, the
effect prototypes (Table 4.2), the distances (and Table 4.3's layout). Each takes the
``Report`` it adds to (``afford.report.build``), the concept service's records (one per
seed) and the figures it drew from the first one's model (None: the sections go without)."""

from __future__ import annotations

import numpy as np

from afford.report.html import mean_sd, table_html
from bus_schema.concept import ConceptFigures, ConceptRecord
from bus_schema.sim import EFFECTS


def verbs(report, records: list[ConceptRecord], figures: ConceptFigures | None) -> None:
    thesis = report.thesis["verb_category_accuracy_pct"]
    rows = []
    for name in ("Type-0", "Type-I", "Type-II", "Type-III"):
        soms = [r.learned.soms[name] for r in records]
        rows.append([name, mean_sd([s.accuracy for s in soms]),
                     mean_sd([s.effect_only for s in soms]), thesis[name]])  # fmt: skip
    printed = [r.learned.soms.get("Type-I-sum") for r in records]
    if all(printed):  # the ablation: Eq. 3.1 as printed (its magnitude)
        rows.append(["Type-I as printed, |sum (v - w)|",
                     mean_sd([p.accuracy for p in printed]),
                     mean_sd([p.effect_only for p in printed]), "–"])  # fmt: skip
    rows.append(["SVL", mean_sd([r.learned.svl.avg for r in records]), "–",
                 thesis["SVL"]])  # fmt: skip
    seeds = ", ".join(str(r.seed) for r in records)
    table = table_html(
        ["method", "accuracy %", "language withheld %", "thesis %"],
        rows,
        f"Verb categories vs ground truth; best of the trials per seed; seeds {seeds}. "
        "Type-I is the city-block distance, Type-0 each node's majority label "
        "(METHOD.md's readings); every map's effects weighted by feature family "
        "(1/sqrt of its size)",
    )
    parts = [table]
    if figures is not None:
        parts.append(_som_figure(report, figures))
    report.section("Verb categories (4.2.1)", *parts)


def _som_figure(report, figures: ConceptFigures) -> str:
    import matplotlib.pyplot as plt

    m = figures.som
    fig, ax = plt.subplots(figsize=(1.6 * m.cols + 1, 1.6 * m.rows + 0.5))
    for i, (label, won) in enumerate(zip(m.labels, m.won, strict=True)):
        r, c = divmod(i, m.cols)
        ax.add_patch(plt.Rectangle((c, -r), 0.95, 0.95, color=f"C{EFFECTS.index(label)}"))
        ax.text(c + 0.47, -r + 0.55, label, ha="center", fontsize=8, color="white")
        ax.text(c + 0.47, -r + 0.25, f"won {won}", ha="center", fontsize=7, color="white")
    ax.set_xlim(0, m.cols)
    ax.set_ylim(-m.rows + 1, 1)
    ax.axis("off")
    return report.figure(fig, "som", f"The {figures.best_som} map: each node's language weight")


#: The prototype signs the physics dictates (x backward, y right): effect, column, index, sign.
PHYSICS_SIGNS = (
    ("moved-left", "position_xyz", 1, "-"),
    ("moved-right", "position_xyz", 1, "+"),
    ("moved-forward", "position_xyz", 0, "-"),
    ("pulled", "position_xyz", 0, "+"),
)


def table_4_2(report, records: list[ConceptRecord], figures: ConceptFigures | None) -> None:
    ours = records[0].prototypes.effects
    thesis = report.thesis["table_4_2_effect_prototypes"]
    columns = list(next(iter(thesis.values())).keys())
    rows = []
    for effect in EFFECTS:
        if effect in ours:
            rows.append([effect, "ours", *(ours[effect].get(c, "") for c in columns)])
        if effect in thesis:
            rows.append(["", "thesis", *(thesis[effect].get(c, "") for c in columns)])
    clusters = records[0].prototypes.clusters
    note = (
        "<p>RGNG on each feature's (|mean|, spread) in units of its perception noise: MDL "
        f"chose {clusters.k} clusters, named {', '.join(clusters.symbols)} by the rule "
        "in services/concept/prototypes.py (a consistent-change cluster gives each of its "
        "features + or - by its own sign). Curvature column: the maximum-curvature "
        "histogram.</p>"
    )
    checks = []
    for effect, column, index, sign in PHYSICS_SIGNS:
        if effect in ours:
            got = ours[effect][column][index]
            checks.append([effect, f"{column}[{index}]", sign, got, "yes" if got == sign else "no"])
    parts = [note, table_html(["effect", "", *columns], rows)]
    if checks:
        parts.append(table_html(["effect", "feature", "physics says", "ours", "match"], checks,
                            "Signs the physics dictates (x backward, y right)"))  # fmt: skip
    if figures is not None:
        parts.append(_prototype_figure(report, figures))
    report.section("Table 4.2: effect prototypes", *parts)


def _prototype_figure(report, figures: ConceptFigures) -> str:
    import matplotlib.pyplot as plt

    p = figures.prototypes
    means, variances, symbols = np.array(p.means), np.array(p.variances), np.array(p.symbols)
    fig, ax = plt.subplots(figsize=(6, 4))
    for symbol in sorted(set(p.symbols)):
        mask = symbols == symbol
        ax.scatter(means[mask], variances[mask], s=8, label=f"'{symbol}'")
    ax.scatter(*np.array(p.centres).T, marker="x", color="k", label="RGNG nodes")
    ax.set_xlabel("mean of the feature's change")
    ax.set_ylabel("variance")
    ax.legend(fontsize=7)
    return report.figure(fig, "prototypes", "Every feature of every effect category in "
                       "(mean, variance), by its cluster's symbol")  # fmt: skip


def distances(report, records: list[ConceptRecord], figures: ConceptFigures | None) -> None:
    rows = []
    for kind in ("d_mm", "d_pm", "d_e"):
        rows.append([kind, mean_sd([r.learned.distance_accuracy[kind] for r in records])])
    parts = [table_html(["distance", "5-fold categorisation accuracy %"], rows)]
    parts.append(
        "<p>The thesis reports distances for the instances of its planning figure (Table "
        "4.3), not an accuracy; the table below does the same for one instance of each "
        "category (the member nearest its category's mean), left out of the exemplars.</p>"
    )
    if figures is not None:
        parts.append(_instance_distances(figures))
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4))
        n = max(r.features for r in figures.costs)
        full = [r for r in figures.costs if r.features == n]
        for kind, style in (("d_mm", "-o"), ("d_pm", "--s"), ("d_e", ":^")):
            ax.plot([r.members for r in full], [1e3 * getattr(r, kind) for r in full], style,
                    label=kind)  # fmt: skip
        ax.set_xlabel("members per category")
        ax.set_ylabel("ms per categorisation")
        ax.legend()
        table = table_html(
            ["members/category", "features", "d_mm ms", "d_pm ms", "d_e ms"],
            [[r.members, r.features, f"{1e3 * r.d_mm:.3f}", f"{1e3 * r.d_pm:.3f}",
              f"{1e3 * r.d_e:.3f}"] for r in figures.costs],
            "Measured cost (thesis 4.6: O(N|E|) vs O(N sum |E_j|)), by the concept service "
            "on its host",
        )  # fmt: skip
        parts += [table, report.figure(fig, "costs", "Categorisation time as categories grow")]
    report.section("Distances (3.5, 4.6)", *parts)


def _instance_distances(figures: ConceptFigures) -> str:
    """Table 4.3's layout: for one instance of each effect category, the distance to every
    category under d_mm, d_pm and d_e; the nearest category marked."""
    rows = []
    for row in figures.instances:
        best = int(np.argmin(row.distances))
        cells = [
            f"{v:.1f} \u25c0" if j == best else f"{v:.1f}" for j, v in enumerate(row.distances)
        ]
        rows.append([f"a {row.category}", row.distance, *cells])
    return table_html(
        ["instance", "distance", *figures.categories],
        rows,
        "Distances of one instance of each category to every category (Table 4.3's "
        "layout; smaller is nearer; \u25c0: the category it is put in)",
    )
