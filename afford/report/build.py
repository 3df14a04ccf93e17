"""``afford report``: the thesis's tables regenerated from a stored run, beside its numbers.

A bus client like any other: the run's interactions and its evaluations come from the
affordance service (``interactions``, ``evaluations``: Table 4.1, one per fold seed), the
learned results and the figures drawn from the model from the concept service
(``results``), wherever each runs and whatever folder it keeps them in. From the data
folder of the command itself come what the experiment's own commands wrote there: the
novel-object answers (``novel.json``, Tables 4.7 and 4.9), the benchmarks' JSON (label
repeatability, plan success, names kept, the odd one out). Writes ``index.html`` and PNG
figures (matplotlib) to the output folder. Every stochastic table shows the mean and the
spread over the seeds found.
"""

from __future__ import annotations

import html
import json
from collections import Counter
from pathlib import Path

import numpy as np

from afford.report import benchmarks as report_benchmarks
from afford.report import inputs, kinect, provenance, setting
from afford.report import language as report_language
from afford.report import page as report_page
from afford.report import tool_use as report_tools
from afford.report import verbs as report_verbs
from afford.report import words as report_words
from afford.report.html import mean_sd, table_html
from bus_schema.affordance import Evaluation
from bus_schema.errors import RpcError
from bus_schema.sim import BEHAVIORS, EFFECTS
from services.common.client import Client
from services.common.experience import iter_run

THESIS = Path(__file__).with_name("assets") / "thesis_figures.json"


class Report:
    def __init__(self, data_dir: Path, out: Path, client: Client):
        self.data = Path(data_dir)
        self.client = client
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.thesis = json.loads(THESIS.read_text())
        self.sections: list[str] = []
        self.figures: list[str] = []
        self._evaluations: dict[tuple[str, str, bool, bool], list[Evaluation]] = {}

    # --- helpers ----------------------------------------------------------------------

    def evaluations(
        self,
        kind: str = "hand",
        selection: str = "relief",
        by_object: bool = False,
        by_tool: bool = False,
    ) -> list[Evaluation]:
        """The affordance service's newest evaluations of that kind, one per fold seed
        (asked once per page: Table 4.1 and its uniform-run comparison share them)."""
        asked = (kind, selection, by_object, by_tool)
        if asked not in self._evaluations:
            reply = self.client.affordance.evaluations(
                kind=kind, selection=selection, by_object=by_object, by_tool=by_tool, timeout=60
            )
            self._evaluations[asked] = reply.evaluations
        return self._evaluations[asked]

    def section(self, title: str, *parts: str) -> None:
        self.sections.append(f"<h2>{html.escape(title)}</h2>" + "".join(parts))

    def table(self, headers: list[str], rows: list[list], caption: str = "") -> str:
        return table_html(headers, rows, caption)

    def figure(self, fig, name: str, caption: str) -> str:
        path = self.out / f"{name}.png"
        fig.savefig(path, dpi=110, bbox_inches="tight")
        self.figures.append(path.name)
        import matplotlib.pyplot as plt

        plt.close(fig)
        caption = html.escape(caption)
        return f'<figure><img src="{path.name}"><figcaption>{caption}</figcaption></figure>'

    # --- sections -----------------------------------------------------------------------

    def data_set(self, run: str, items) -> None:
        counts = {b: Counter() for b in BEHAVIORS}
        unseen = 0
        for item in items:
            if item.truth.unseen:
                unseen += 1
                continue
            counts[item.behavior][item.label] += 1
        rows = [[b, *(counts[b][e] for e in EFFECTS), sum(counts[b].values())] for b in BEHAVIORS]
        objects = len({i.object for i in items})
        instances = len({(i.object, i.placement) for i in items})
        thesis = self.thesis["data_set"]
        text = (
            f"<p>Run <b>{html.escape(run)}</b>: {len(items)} interactions, {objects} objects, "
            f"{instances} noun instances ({unseen} interactions whose object perception "
            f"did not see, left out). Thesis: {thesis['objects']} objects, "
            f"{thesis['noun_instances']} noun instances, {thesis['behaviors']} behaviors, "
            f"{thesis['effects']} effects.</p>"
        )
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(8, 3.5))
        bottom = np.zeros(len(BEHAVIORS))
        for e in EFFECTS:
            values = np.array([counts[b][e] for b in BEHAVIORS])
            ax.bar(BEHAVIORS, values, bottom=bottom, label=e)
            bottom += values
        ax.set_ylabel("interactions")
        ax.legend(fontsize=7, ncol=4)
        fig_html = self.figure(fig, "labels", "Effect labels given by the tutor, per behavior")
        self.section("Data set", text, table_html(["behavior", *EFFECTS, "total"], rows), fig_html)

    def table_4_1(self) -> None:
        evals = self.evaluations()
        thesis = self.thesis["table_4_1_effect_prediction_5fold_pct"]
        if not evals:
            self.section("Table 4.1: effect prediction", "<p>No evaluation yet.</p>")
            return
        grouped = self.evaluations(by_object=True)
        ablation = self.evaluations(selection="geometry")
        ceiling_path = self.data / "label_repeatability.json"
        ceiling = (
            inputs.read(ceiling_path, inputs.LabelRepeatability) if ceiling_path.exists() else None
        )
        rows = []
        for b in BEHAVIORS:
            runs = [e.behaviors[b] for e in evals if b in e.behaviors]
            if not runs:
                rows.append([b, "not evaluated"] + [""] * 8)
                continue
            t = thesis.get(b, {})
            by_object = [e.behaviors[b].avg for e in grouped if b in e.behaviors]
            rows.append(
                [
                    b,
                    runs[0].samples,
                    label_shares(evals[0].labels.get(b, {})),
                    mean_sd([r.avg for r in runs]),
                    mean_sd([r.max for r in runs]),
                    mean_sd([r.min for r in runs]),
                    mean_sd(by_object),
                    f"{ceiling.repeatability[b]:.1f}" if ceiling else "–",
                    f"{t.get('avg')}/{t.get('max')}/{t.get('min')}",
                    "yes" if np.mean([r.avg for r in runs]) >= t.get("avg", 90) else "no",
                ]
            )
        if ablation:
            for row in rows:
                runs = [e.behaviors[row[0]] for e in ablation if row[0] in e.behaviors]
                row.append(mean_sd([r.avg for r in runs]) if runs else "–")
        seeds = ", ".join(str(e.seed) for e in evals)
        note = (
            f"ceiling: label repeatability, {ceiling.placements} placements nudged "
            f"{'4 ways' if ceiling.directions == 4 else 'once'} "
            "(benchmarks/bench_labels.py --json data/label_repeatability.json)"
            if ceiling
            else "ceiling: run benchmarks/bench_labels.py --json data/label_repeatability.json"
        )
        table = table_html(
            ["behavior", "samples", "labels %", "avg %", "max %", "min %", "by object, avg %",
             "ceiling %", "thesis avg/max/min", ">= thesis"]
            + (["pose + size only, avg %"] if ablation else []),
            rows,
            f"5-fold stratified CV, mean ± sd over fold seeds {seeds}; by object: folds grouped "
            f"by object (objects never seen in training); {note}",
        )  # fmt: skip
        fig = confusion_figure(evals)
        fig.tight_layout()
        self.section(
            "Table 4.1: effect prediction per behavior",
            table,
            self.figure(
                fig,
                "confusion",
                f"Out-of-fold confusion matrices, each row normalised to 1 (the share of the "
                f"tutor's label predicted as each effect), counts summed over fold seeds {seeds}",
            ),
        )

    def table_4_1_uniform(self) -> None:
        """Table 4.1 of the uniform run beside the margin run's (``afford run --uniform``,
        or ``afford collect --full --uniform`` and ``afford evaluate --run ...``)."""
        flat = self.evaluations("uniform")
        if not flat:
            return
        groups = (flat, self.evaluations("uniform", by_object=True), self.evaluations(),
                  self.evaluations(by_object=True))  # fmt: skip
        rows = []
        for b in BEHAVIORS:
            cells = [mean_sd([e.behaviors[b].avg for e in g if b in e.behaviors]) for g in groups]
            rows.append([b, label_shares(flat[0].labels.get(b, {})), *cells])
        seeds = ", ".join(str(e.seed) for e in flat)
        self.section(
            "Table 4.1 without the placements' margins (uniform placements)",
            table_html(
                [
                    "behavior",
                    "labels % (uniform)",
                    "uniform avg %",
                    "uniform by object %",
                    "margins avg %",
                    "margins by object %",
                ],
                rows,
                f"Run {flat[0].run}: the same number of placements drawn uniformly over the "
                "table in front of the robot with no margin to the arms' reach "
                f"(sim/uniform.py); 5-fold CV, fold seeds {seeds}",
            ),  # fmt: skip
        )

    def concepts(self):
        """The concept service's newest results (one per seed) and figures; (None, why)
        when it does not answer."""
        try:
            return self.client.concept.results(timeout=300), ""
        except RpcError as exc:
            return None, str(exc)

    # --- the page ---------------------------------------------------------------------

    def build(self) -> Path:
        concepts, why = self.concepts()
        records = concepts.records if concepts else []
        try:
            run, _, items = iter_run(self.client.affordance, records[0].run if records else "")
            items = list(items)
        except RpcError as exc:  # no store, no run, or no affordance service up
            raise FileNotFoundError(exc.message) from None
        self.data_set(run, items)
        setting.placement_map(self, items)
        setting.relief_families(self, items)
        self.table_4_1()
        self.table_4_1_uniform()
        if records:
            figures = concepts.figures
            report_verbs.verbs(self, records, figures)
            report_verbs.table_4_2(self, records, figures)
            report_verbs.distances(self, records, figures)
            report_words.words(self, records)
            report_words.word_prototypes(self, records)
            report_words.relative(self, records)
            report_words.adverbs(self, records)
        else:
            text = why or "none learned yet (`afford learn`)"
            self.section("Concepts", f"<p>No concepts: {html.escape(text)}.</p>")
        report_words.novel(self)
        report_benchmarks.plan_success(self)
        report_tools.tool_pushes(self)
        report_benchmarks.names_kept(self)
        report_benchmarks.odd_one_out(self)
        report_language.corpus_section(self)
        kinect.kinect_frame(self)
        config = next((r.config for r in self.client.affordance.runs().runs if r.run == run), {})
        provenance.provenance(self, run, config)
        page = (
            "<!doctype html><meta charset=utf-8><title>Affordance concepts report</title>"
            "<style>body{font-family:sans-serif;max-width:1300px;margin:auto}"
            "table{border-collapse:collapse;margin:8px 0;font-size:12px}"
            "td,th{border:1px solid #bbb;padding:2px 6px;font-family:monospace}"
            "caption{text-align:left;font-style:italic}</style>"
            "<h1>Learning verb, noun and adjective concepts from affordances</h1>"
            "<p>Our figures beside those of Yuruten (2012), regenerated from the stored run."
            "</p>" + "".join(self.sections) + report_page.IMAGE_CHECK
        )
        page = report_page.write_csvs(page, self.out)  # every table also as CSV
        index = self.out / "index.html"
        index.write_text(page)
        return index


def label_shares(labels: dict[str, int]) -> str:
    """A behavior's labels as shares in %, the commonest first ("–" when none)."""
    total = sum(labels.values()) or 1
    ranked = sorted(labels.items(), key=lambda kv: -kv[1])
    return ", ".join(f"{k} {100 * v / total:.0f}" for k, v in ranked) or "–"


def confusion_figure(evals: list[Evaluation]):
    """Table 4.1's out-of-fold confusion matrices, per behavior, rows normalised."""
    import matplotlib.pyplot as plt
    from sklearn.metrics import ConfusionMatrixDisplay

    fig, axes = plt.subplots(2, 3, figsize=(14, 9))
    for ax, b in zip(axes.ravel(), BEHAVIORS, strict=True):
        counts = sum(np.array(e.confusion.get(b, np.zeros((8, 8))), float) for e in evals)
        seen = counts.sum(axis=1) > 0  # the labels this behavior gave at all
        shown = [k for k, e in enumerate(EFFECTS) if seen[k] or counts[:, k].sum() > 0]
        matrix = counts[np.ix_(shown, shown)]
        rows_sum = matrix.sum(axis=1, keepdims=True)
        share = np.divide(matrix, rows_sum, out=np.zeros_like(matrix), where=rows_sum > 0)
        display = ConfusionMatrixDisplay(share, display_labels=[EFFECTS[k][:9] for k in shown])
        display.plot(ax=ax, cmap="Blues", colorbar=False, values_format=".2f")
        ax.set_title(f"{b} (n = {int(counts.sum())})", fontsize=9)
        ax.tick_params(labelsize=6)
        ax.set_xlabel("predicted", fontsize=7)
        ax.set_ylabel("tutor's label", fontsize=7)
        for text in display.text_.ravel():
            text.set_fontsize(6)
    return fig


def cmd_report(session, config, output=None) -> int:
    import matplotlib

    matplotlib.use("Agg")
    out = Path(output or Path(config.data_dir) / "report")
    try:
        index = Report(Path(config.data_dir), out, Client(session, config.robot)).build()
    except FileNotFoundError as exc:
        print(f"afford report: {exc}")
        return 1
    except inputs.BadFile as exc:  # a data file of another shape: named, not half a page
        print(f"afford report: {exc}")
        return 2
    print(f"report written to {index}")
    return 0
