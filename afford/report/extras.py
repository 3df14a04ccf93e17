"""Sections of the report past the thesis's tables: where each placement was and what each
behavior did there (a top-down map), which feature families ReliefF weighs per behavior, a
Kinect frame with perception's boxes drawn, the provenance of the page, every table as a
CSV file, and a check that every image of the page decodes (the browser test reads it)."""

from __future__ import annotations

import csv
import html
import logging
import os
import platform
import sys
import time
from html.parser import HTMLParser
from pathlib import Path

import numpy as np

from afford.report import inputs
from bus_schema.sim import BEHAVIORS, EFFECTS

FAMILIES = ("azimuth", "zenith", "curv_min", "curv_max", "shape_index", "box pose", "box size")
PACKAGES = ("afford", "eclipse-zenoh", "pybullet", "mujoco", "scikit-learn", "numpy", "scipy")
# after load, the page writes what became of its images into #image-check (a browser test
# reads it with --dump-dom): "images N, broken M: names"
IMAGE_CHECK = (
    '<p id="image-check">images not checked (no script)</p><script>'
    "window.addEventListener('load',()=>{const imgs=[...document.images];"
    "const bad=imgs.filter(i=>!i.complete||i.naturalWidth===0).map(i=>i.getAttribute('src'));"
    "document.getElementById('image-check').textContent="
    "`images ${imgs.length}, broken ${bad.length}: ${bad.join(' ')}`;});</script>"
)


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


def kinect_frame(report) -> None:
    """The Kinect's RGB frame now, with perception's boxes projected into it."""
    from bus_schema import keys
    from bus_schema.arrays import decode_array
    from bus_schema.errors import RpcError
    from services.common.transform import fetch_transform

    client = report.client
    try:
        grab = client.kinect.grab(noise=False, timeout=20)
        snap = client.perception.snapshot(frames=1, timeout=60)
    except RpcError as exc:
        report.section("What the Kinect sees", f"<p>No frame: {html.escape(exc.message)}.</p>")
        return
    key = keys.calibration_transform(client.robot)
    matrix = fetch_transform(client.session, key, logging.getLogger("afford.report"), 5.0)
    rgb = decode_array(grab.rgb, "rgb", dtype="uint8", shape=(None, None, 3))
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 6))
    ax.imshow(rgb)
    ax.set_axis_off()
    k = grab.info
    drawn = 0
    if matrix is not None:
        to_camera = np.linalg.inv(matrix)
        for obj in snap.objects:
            if obj.presence <= 0:
                continue
            corners = box_corners(np.array(obj.box))
            cam = corners @ to_camera[:3, :3].T + to_camera[:3, 3]
            if (cam[:, 2] <= 0).any():
                continue
            u = k.fx * cam[:, 0] / cam[:, 2] + k.cx
            v = k.fy * cam[:, 1] / cam[:, 2] + k.cy
            for a, b in EDGES:
                ax.plot([u[a], u[b]], [v[a], v[b]], color="lime", linewidth=1)
            ax.text(u.min(), v.min() - 4, f"#{obj.id}", color="lime", fontsize=8)
            drawn += 1
    caption = (
        f"The Kinect's RGB frame at sim time {grab.sim_time:.2f} s, perception's "
        f"{drawn} box(es) drawn from the calibrated transform"
    )
    report.section("What the Kinect sees", report.figure(fig, "kinect", caption))


EDGES = [(0, 1), (1, 3), (3, 2), (2, 0), (4, 5), (5, 7), (7, 6), (6, 4), (0, 4), (1, 5),
         (2, 6), (3, 7)]  # fmt: skip


def box_corners(box: np.ndarray) -> np.ndarray:
    """The 8 corners of a perceived box (x, y, z, theta, dim_x, dim_y, dim_z; z the centre),
    robot frame."""
    x, y, z, theta, dx, dy, dz = box
    c, s = np.cos(theta), np.sin(theta)
    out = []
    for sx in (-0.5, 0.5):
        for sy in (-0.5, 0.5):
            for sz in (-0.5, 0.5):
                u, v = sx * dx, sy * dy
                out.append((x + c * u - s * v, y + s * u + c * v, z + sz * dz))
    return np.array(out)


def provenance(report, run: str, config: dict) -> None:
    """What made this page: the commit, the packages, the run's settings, the machine."""
    from importlib.metadata import PackageNotFoundError, version

    def installed(name: str) -> str:
        try:
            return version(name)
        except PackageNotFoundError:
            return "not installed"

    from afford.bus.record import git_commit

    commit = git_commit()
    rows = [
        ["written", time.strftime("%Y-%m-%d %H:%M:%S %Z")],
        ["commit", commit],
        ["python", sys.version.split()[0]],
        ["machine", f"{platform.node()} ({platform.machine()}, {os.cpu_count()} CPUs)"],
        ["run", run],
        *[[f"run setting {k}", str(v)] for k, v in sorted(config.items())],
        *[[f"package {p}", installed(p)] for p in PACKAGES],
        *[[k, v] for k, v in sorted(os.environ.items()) if k.startswith("AFFORD_")],
    ]
    report.section("Provenance", report.table(["what", "value"], rows))


class _Tables(HTMLParser):
    """The cells of every <table> of a page, row by row."""

    def __init__(self):
        super().__init__()
        self.tables: list[list[list[str]]] = []
        self.cell: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self.tables.append([])
        elif tag == "tr" and self.tables:
            self.tables[-1].append([])
        elif tag in ("td", "th"):
            self.cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self.cell is not None and self.tables:
            self.tables[-1][-1].append("".join(self.cell).strip())
            self.cell = None

    def handle_data(self, data):
        if self.cell is not None:
            self.cell.append(data)


def write_csvs(page: str, out: Path) -> str:
    """Every table of ``page`` as ``table-NN.csv`` in ``out``; the page with a link to each
    file after its table."""
    parser = _Tables()
    parser.feed(page)
    for n, rows in enumerate(parser.tables, start=1):
        with open(out / f"table-{n:02d}.csv", "w", newline="") as handle:
            csv.writer(handle).writerows(rows)
    parts = page.split("</table>")
    linked = [
        part + f'</table><p class="csv"><a href="table-{n:02d}.csv">table-{n:02d}.csv</a></p>'
        for n, part in enumerate(parts[:-1], start=1)
    ]
    return "".join(linked) + parts[-1]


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
