"""The report's verb-concept sections (thesis 4.2-4.3, 3.5): the SOM types and SVL, the
effect prototypes (Table 4.2), the distances (and Table 4.3's layout). Each takes the
``Report`` it adds to (``afford.report.build``)."""

from __future__ import annotations

import numpy as np

from afford.report.html import mean_sd, table_html
from bus_schema.sim import EFFECTS


def verbs(report, concepts: list[dict], model) -> None:
    thesis = report.thesis["verb_category_accuracy_pct"]
    rows = []
    for name in ("Type-0", "Type-I", "Type-II", "Type-III"):
        values = [c["results"]["soms"][name]["accuracy"] for c in concepts]
        only = [c["results"]["soms"][name].get("effect_only") for c in concepts]
        rows.append([name, mean_sd(values), mean_sd(only), thesis[name]])
    printed = [c["results"]["soms"].get("Type-I-sum") for c in concepts]
    if all(printed):  # the ablation: Eq. 3.1 as printed (its magnitude)
        rows.append(["Type-I as printed, |sum (v - w)|",
                     mean_sd([p["accuracy"] for p in printed]),
                     mean_sd([p.get("effect_only") for p in printed]), "–"])  # fmt: skip
    rows.append(["SVL", mean_sd([c["results"]["svl"]["avg"] for c in concepts]), "–",
                 thesis["SVL"]])  # fmt: skip
    seeds = ", ".join(str(c["seed"]) for c in concepts)
    table = table_html(
        ["method", "accuracy %", "language withheld %", "thesis %"],
        rows,
        f"Verb categories vs ground truth; best of the trials per seed; seeds {seeds}. "
        "Type-I is the city-block distance, Type-0 each node's majority label "
        "(METHOD.md's readings); every map's effects weighted by feature family "
        "(1/sqrt of its size)",
    )
    parts = [table]
    if model is not None:
        parts.append(_som_figure(report, model))
    report.section("Verb categories (4.2.1)", *parts)


def _som_figure(report, model) -> str:
    import matplotlib.pyplot as plt

    m = model.som_map
    fig, ax = plt.subplots(figsize=(1.6 * m.cols + 1, 1.6 * m.rows + 0.5))
    for i in range(m.n_labels):
        r, c = divmod(i, m.cols)
        label = EFFECTS[int(m.weights[i, -1])]
        won = m.counts[i].get(m.n_features, {})
        total = int(sum(won.values()))
        ax.add_patch(plt.Rectangle((c, -r), 0.95, 0.95, color=f"C{EFFECTS.index(label)}"))
        ax.text(c + 0.47, -r + 0.55, label, ha="center", fontsize=8, color="white")
        ax.text(c + 0.47, -r + 0.25, f"won {total}", ha="center", fontsize=7, color="white")
    ax.set_xlim(0, m.cols)
    ax.set_ylim(-m.rows + 1, 1)
    ax.axis("off")
    return report.figure(fig, "som", f"The {model.best_som} map: each node's language weight")


def table_4_2(report, concepts: list[dict], model) -> None:
    ours = concepts[0]["results"]["effect_prototypes"]
    thesis = report.thesis["table_4_2_effect_prototypes"]
    columns = list(next(iter(thesis.values())).keys())
    rows = []
    for effect in EFFECTS:
        if effect in ours:
            rows.append([effect, "ours", *(ours[effect].get(c, "") for c in columns)])
        if effect in thesis:
            rows.append(["", "thesis", *(thesis[effect].get(c, "") for c in columns)])
    clusters = concepts[0]["results"]["effect_clusters"]
    note = (
        "<p>RGNG on each feature's (|mean|, spread) in units of its perception noise: MDL "
        f"chose {clusters['k']} clusters, named {', '.join(clusters['symbols'])} by the rule "
        "in services/concept/prototypes.py (a consistent-change cluster gives each of its "
        "features + or - by its own sign). Curvature column: the maximum-curvature "
        "histogram.</p>"
    )
    checks = []
    for effect, column, index, sign in (
        ("push-left", "position_xyz", 1, "-"),
        ("moved-left", "position_xyz", 1, "-"),
        ("moved-right", "position_xyz", 1, "+"),
        ("moved-forward", "position_xyz", 0, "-"),
        ("pulled", "position_xyz", 0, "+"),
    ):
        if effect in ours:
            got = ours[effect][column][index]
            checks.append([effect, f"{column}[{index}]", sign, got, "yes" if got == sign else "no"])
    parts = [note, table_html(["effect", "", *columns], rows)]
    if checks:
        parts.append(table_html(["effect", "feature", "physics says", "ours", "match"], checks,
                            "Signs the physics dictates (x backward, y right)"))  # fmt: skip
    if model is not None:
        parts.append(_prototype_figure(report, model))
    report.section("Table 4.2: effect prototypes", *parts)


def _prototype_figure(report, model) -> str:
    import matplotlib.pyplot as plt

    p = model.effect_prototypes
    fig, ax = plt.subplots(figsize=(6, 4))
    for symbol in sorted(set(p.symbols.ravel())):
        mask = p.symbols == symbol
        ax.scatter(p.means[mask], p.variances[mask], s=8, label=f"'{symbol}'")
    ax.scatter(*p.clusters.centres.T, marker="x", color="k", label="RGNG nodes")
    ax.set_xlabel("mean of the feature's change")
    ax.set_ylabel("variance")
    ax.legend(fontsize=7)
    return report.figure(fig, "prototypes", "Every feature of every effect category in "
                       "(mean, variance), by its cluster's symbol")  # fmt: skip


def distances(report, concepts: list[dict], model) -> None:
    rows = []
    for kind in ("d_mm", "d_pm", "d_e"):
        values = [c["results"]["distance_accuracy"][kind] for c in concepts]
        rows.append([kind, mean_sd(values)])
    parts = [table_html(["distance", "5-fold categorisation accuracy %"], rows)]
    parts.append(
        "<p>The thesis reports distances for the instances of its planning figure (Table "
        "4.3), not an accuracy; the table below does the same for one instance of each "
        "category (the member nearest its category's mean), left out of the exemplars.</p>"
    )
    if model is not None:
        parts.append(_instance_distances(model))
        from services.concept.costs import measure

        p = model.effect_prototypes
        n = p.means.shape[1]
        rows = measure(p.means, p.variances, p.symbols != "*",
                       features=(n // 4, n // 2, n))  # fmt: skip
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4))
        for kind, style in (("d_mm", "-o"), ("d_pm", "--s"), ("d_e", ":^")):
            full = [r for r in rows if r["features"] == n]
            ax.plot([r["members"] for r in full], [1e3 * r[kind] for r in full], style,
                    label=kind)  # fmt: skip
        ax.set_xlabel("members per category")
        ax.set_ylabel("ms per categorisation")
        ax.legend()
        table = table_html(
            ["members/category", "features", "d_mm ms", "d_pm ms", "d_e ms"],
            [[r["members"], r["features"], f"{1e3 * r['d_mm']:.3f}",
              f"{1e3 * r['d_pm']:.3f}", f"{1e3 * r['d_e']:.3f}"] for r in rows],
            "Measured cost (thesis 4.6: O(N|E|) vs O(N sum |E_j|))",
        )  # fmt: skip
        parts += [table, report.figure(fig, "costs", "Categorisation time as categories grow")]
    report.section("Distances (3.5, 4.6)", *parts)


def _instance_distances(model) -> str:
    """Table 4.3's layout: for one instance of each effect category (its member nearest
    the category mean), the distance to every category under d_mm, d_pm and d_e; the
    nearest category marked (the instance itself is left out of the exemplars)."""
    from core import distances

    p = model.effect_prototypes
    mask = p.symbols != "*"
    rows = []
    for c in p.categories:
        members = model.members[c]
        k = int(np.argmin(np.linalg.norm(members - p.means[p.categories.index(c)], axis=1)))
        f = members[k]
        others = [model.members[o] if o != c else np.delete(members, k, axis=0)
                  for o in p.categories]  # fmt: skip
        if any(len(m) == 0 for m in others):
            continue  # a category of one member: no exemplar left for d_e
        for kind in distances.DISTANCES:
            d = distances.distances(f, kind, p.means, p.variances, mask, others)
            best = int(np.argmin(d))
            cells = [f"{v:.1f} \u25c0" if j == best else f"{v:.1f}" for j, v in enumerate(d)]
            rows.append([f"a {c}", kind, *cells])
    return table_html(
        ["instance", "distance", *p.categories],
        rows,
        "Distances of one instance of each category to every category (Table 4.3's "
        "layout; smaller is nearer; \u25c0: the category it is put in)",
    )
