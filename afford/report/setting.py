"""The affordances' setting, past the thesis's tables: where each placement was and what
each behavior did there (a top-down map), and which feature families ReliefF weighs per
behavior."""

from __future__ import annotations

import numpy as np

from bus_schema.sim import BEHAVIORS, EFFECTS

FAMILIES = ("azimuth", "zenith", "curv_min", "curv_max", "shape_index", "box pose", "box size")


def family(name: str) -> str | None:
    for f in FAMILIES[:5]:
        if name.startswith(f + "_"):
            return f
    if name in ("pos_x", "pos_y", "pos_z", "theta"):
        return "box pose"
    if name in ("dim_x", "dim_y", "dim_z"):
        return "box size"
    return None  # presence: 1 for every seen object


def placement_map(report, items) -> None:
    """Per behavior, each interaction's object where it stood before (ground truth, top
    down: y across, x away from the robot), coloured by the tutor's label."""
    import matplotlib.pyplot as plt

    colours = dict(zip(EFFECTS, plt.get_cmap("tab10").colors, strict=False))
    fig, axes = plt.subplots(2, 3, figsize=(13, 8.5), sharex=True, sharey=True)
    for ax, behavior in zip(axes.ravel(), BEHAVIORS, strict=True):
        mine = [i for i in items if i.behavior == behavior and i.truth.before is not None]
        for effect in EFFECTS:
            points = [i.truth.before.pos[:2] for i in mine if i.label == effect]
            points = np.array(points).reshape(-1, 2)
            if len(points):
                ax.scatter(points[:, 1], points[:, 0], s=9, color=colours[effect], label=effect)
        ax.set_title(f"{behavior} ({len(mine)})", fontsize=9)
        ax.set_aspect("equal")
    axes[0, 0].invert_yaxis()  # shared by all: the robot (x = 0) below, looking up the page
    shown = {}
    for ax in axes.ravel():
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            shown.setdefault(label, handle)
    order = [e for e in EFFECTS if e in shown]
    fig.legend([shown[e] for e in order], order, loc="upper center", ncol=len(order), fontsize=8)
    fig.supxlabel("y (m): the robot's left is negative")
    fig.supylabel("x (m): more negative is further from the robot")
    report.section(
        "Where each behavior was tried, and what it did",
        report.figure(
            fig,
            "placements",
            "Top-down map of the object's position before each behavior (ground truth), "
            "coloured by the tutor's effect label",
        ),
    )


def relief_families(report, items) -> None:
    """ReliefF weights (``core.relief``, as training computes them) of the perceived
    features before each behavior, summed by feature family and normalised per behavior."""
    from core.features import LAYOUT
    from core.relief import relieff

    families = [family(n) for n in LAYOUT]
    rows, matrix = [], []
    for behavior in BEHAVIORS:
        mine = [i for i in items if i.behavior == behavior and not i.truth.unseen]
        y = np.array([i.label for i in mine])
        if len(mine) < 6 or len(set(y)) < 2:
            continue
        x = np.array([i.before for i in mine])
        varying = np.flatnonzero(x.std(axis=0) > 0)
        weights = np.zeros(x.shape[1])
        weights[varying] = relieff(x[:, varying], y, min(10, len(x) - 1))
        positive = np.clip(weights, 0, None)
        sums = np.array([positive[[k for k, f in enumerate(families) if f == g]].sum()
                         for g in FAMILIES])  # fmt: skip
        share = sums / sums.sum() if sums.sum() > 0 else sums
        matrix.append(share)
        rows.append([behavior, *(f"{100 * s:.0f}" for s in share)])
    if not rows:
        report.section("Which features matter", "<p>Too few interactions for ReliefF.</p>")
        return
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 3.6))
    image = ax.imshow(np.array(matrix) * 100, cmap="viridis", aspect="auto")
    ax.set_xticks(range(len(FAMILIES)), FAMILIES, rotation=30, fontsize=8)
    ax.set_yticks(range(len(rows)), [r[0] for r in rows], fontsize=8)
    fig.colorbar(image, label="% of the positive ReliefF weight")
    table = report.table(
        ["behavior", *FAMILIES],
        rows,
        "ReliefF (core.relief, 10 neighbours) on the features perceived before each behavior, "
        "positive weight summed by family, % per behavior",
    )
    report.section(
        "Which features matter (ReliefF by feature family)",
        table,
        report.figure(fig, "relief", "Share of the ReliefF weight by feature family"),
    )
