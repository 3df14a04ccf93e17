"""The report's adjective and noun sections: Table 4.4 and the noun accuracies, Tables 4.5,
4.6 and 4.8 (prototypes), Tables 4.7 and 4.9 (novel objects); beyond the thesis (5.1) the
relative adjectives and the adverbs."""

from __future__ import annotations

from afford.report import inputs
from afford.report.html import guess, mean_sd, table_html
from bus_schema.concept import (
    AdverbLearned,
    AdverbsLearned,
    ConceptRecord,
    RelativeLearned,
    Skipped,
    WordFigure,
)
from bus_schema.sim import BEHAVIORS, EFFECTS

#: the word models in the report's columns: the thesis's three, then past it the naming
#: candidate on affordances and appearance together (AS) and A48 + manner (A48M)
WORD_INPUTS = ("A48", "A8", "S", "AS", "A48M")


def _name(source: str, target: str) -> str:
    suffix = "NL" if target == "noun" else "AL"
    return f"{source}{suffix}" if source == "S" else f"{source}-{suffix}"


def words(report, concepts: list[ConceptRecord]) -> None:
    thesis = report.thesis["table_4_4_adjective_accuracy_5fold_pct"]
    nouns = report.thesis["noun_accuracy_5fold_pct"]
    rows = []
    for target in ("edgy-round", "short-tall", "thin-thick", "noun"):
        for source in WORD_INPUTS:
            name = _name(source, target)
            found = [c.learned.words.get(f"{name}:{target}") for c in concepts]
            cells = [cell for cell in found if isinstance(cell, WordFigure)]
            if not cells:
                continue
            chosen = [c.learned.naming.get(target) for c in concepts]
            held = [ch.held_out for ch in chosen if ch is not None and ch.model == name]
            picked = len(held)
            mark = f"{picked} of {len(concepts)}" if picked else ""
            if held:
                mark += f" (held out {mean_sd(held)})"
            source_thesis = nouns if target == "noun" else thesis[target]
            rows.append([
                target if source == WORD_INPUTS[0] else "", name,
                mean_sd([cell.avg for cell in cells]),
                mean_sd([cell.by_object for cell in cells]),
                source_thesis.get(name, "–"), mark,
            ])  # fmt: skip
    report.section(
        "Table 4.4 and nouns: adjective and noun learning",
        table_html(
            ["target", "model", "accuracy %", "by object %", "thesis %", "names by default"],
            rows,
            "5-fold CV over noun instances; 'by object': folds grouped by object, so the test "
            "objects were never seen (the affordance predictors behind A48, A8, AS and A48M "
            "were trained on every object). 'names by default': in how many seeds the "
            "by-object ranking chose the model for the language, and the by-object figure "
            "of that choice made without the fold it is scored on. AS: A48 and appearance "
            "side by side; A48M: A48 and the adverb models' manner probabilities of each "
            "push and the pull (past the thesis; not a naming candidate)",
        ),
    )


def word_prototypes(report, concepts: list[ConceptRecord]) -> None:
    ours = concepts[0].prototypes
    t45 = report.thesis["table_4_5_adjective_prototypes_A48"]
    rows = []
    for adjective in t45:
        mine = ours.adjectives_a48.get(adjective, {})
        rows.append([adjective, "ours", *(mine.get(b, "") for b in BEHAVIORS)])
        rows.append(["", "thesis", *(t45[adjective].get(b, "") for b in BEHAVIORS)])
    t46 = report.thesis["table_4_6_adjective_prototypes_A8"]
    rows8 = [[a, ours.adjectives_a8.get(a, ""), t46[a]] for a in t46]
    t48 = report.thesis["table_4_8_noun_prototypes"]
    mine = ours.nouns
    columns = list(next(iter(t48.values())).keys())
    noun_rows = []
    for noun in t48:
        noun_rows.append([noun, "ours", *(mine.get(noun, {}).get(c, "") for c in columns)])
        noun_rows.append(["", "thesis", *(t48[noun].get(c, "") for c in columns)])
    order = " ".join(EFFECTS)
    report.section(
        "Tables 4.5, 4.6, 4.8: adjective and noun prototypes",
        table_html(["adjective", "", *BEHAVIORS], rows,
               f"Table 4.5 (A48): per behavior, 8 effects in the order {order}"),
        table_html(["adjective", "ours (A8)", "thesis"], rows8, "Table 4.6 (A8)"),
        table_html(["noun", "", *columns], noun_rows, "Table 4.8: noun prototypes"),
    )  # fmt: skip


def _learned(report, found: list, kind: type, title: str) -> list:
    """The seeds' figures of ``kind`` that were learned; none: the section says why not."""
    learned = [r for r in found if isinstance(r, kind)]
    if not learned:
        why = next((r.why for r in found if isinstance(r, Skipped)), "not learned")
        report.section(title, f"<p>Not learned: {why}.</p>")
    return learned


def relative(report, concepts: list[ConceptRecord]) -> None:
    """Relative adjectives (thesis 5.1, Figure 5.1): per pair, the affordance + spatial
    model (AS) against the appearance baseline (P), over pairs and on novel pairs."""
    found = [c.learned.relative for c in concepts]
    learned = _learned(report, found, RelativeLearned, "Relative adjectives (5.1)")
    if not learned:
        return
    rows = []
    for pair, first in learned[0].pairs.items():
        row = [pair, f"more {pair.split('-')[1]}"]
        for name in ("AS", "P"):
            row.append(mean_sd([r.pairs[pair][name].avg for r in learned]))
            row.append(mean_sd([r.pairs[pair][name].novel_pairs for r in learned]))
        row.append(f"{first['AS'].pairs:.0f} / {first['AS'].novel_tested:.0f}")
        rows.append(row)
    headers = ["pair", "asks", "AS %", "AS novel pairs %", "P %", "P novel pairs %",
               "pairs / novel tested"]  # fmt: skip
    report.section(
        "Relative adjectives (5.1)",
        "<p>Is one object taller, thicker, rounder than another? Pairs of noun instances of "
        "different objects, the answer from the objects' true geometry (pairs within 1 cm "
        "left out); a ranking model (logistic regression on the pair's difference, no "
        "intercept) on the affordances and the perceived position and size (AS, the "
        "thesis's Figure 5.1) and, as the baseline, on the whole appearance (P). 5-fold "
        f"over pairs, and on novel pairs (no test object in any training pair); mean ± sd "
        f"over {len(learned)} seed(s).</p>",
        table_html(headers, rows),
    )


def adverbs(report, concepts: list[ConceptRecord]) -> None:
    """Adverbs (thesis 5.1): per moving behavior and pair, the words' counts, chance, the
    A48 and appearance (S) models and the appearance-without-the-behavior baseline
    (S-all), stratified and by object, and the ceiling where bench_labels measured it."""
    found = [c.learned.adverbs for c in concepts]
    learned = _learned(report, found, AdverbsLearned, "Adverbs (5.1)")
    if not learned:
        return
    path = report.data / "label_repeatability.json"
    ceiling = inputs.read(path, inputs.LabelRepeatability).adverbs if path.exists() else {}
    rows, bars = [], []
    for behavior, pairs in learned[0].behaviors.items():
        for pair, first in pairs.items():
            counts = ", ".join(f"{w} {n}" for w, n in sorted(first.counts.items()))
            row = [behavior, pair, counts, f"{first.chance:.1f}"]
            if not isinstance(first, AdverbLearned):
                rows.append([*row, *(["–"] * 6), first.why])
                continue
            each = [r.behaviors[behavior][pair] for r in learned]
            each = [e for e in each if isinstance(e, AdverbLearned)]
            for name in ("A48", "S", "S-all"):
                row.append(mean_sd([e.models[name].avg for e in each]))
                row.append(mean_sd([e.models[name].by_object for e in each]))
            share = ceiling.get(behavior, {}).get(pair)
            rows.append([*row, "–" if share is None else f"{share:.1f}"])
            mean = {n: sum(e.models[n].avg for e in each) / len(each)
                    for n in ("A48", "S", "S-all")}  # fmt: skip
            bars.append((f"{behavior}\n{pair}", first.chance, mean, share))
    headers = ["behavior", "pair", "words (seed 0)", "chance %", "A48 %", "A48 by object %",
               "S %", "S by object %", "S-all %", "S-all by object %", "ceiling %"]  # fmt: skip
    where = (
        "ceiling: the share of nudged placements whose adverb held "
        "(benchmarks/bench_labels.py --json data/label_repeatability.json)"
        if ceiling
        else "ceiling: run benchmarks/bench_labels.py --json data/label_repeatability.json"
    )
    report.section(
        "Adverbs (5.1)",
        "<p>How a push or the pull moves an object: near or far (at least 15 cm), sliding or "
        "rolling (its turn over times its radius at least half its path), smoothly or jerkily "
        "(its speed fell below half its peak for 0.1 s and rose again), by the adverb tutor "
        "from the stored pose series of every move (core/motion.py). Learned per behavior "
        "from what perception saw before acting: the affordance vector where the object stood "
        "(A48) and the whole appearance (S); the baselines are chance (the commoner word) and "
        "S-all, the appearance without the behavior (one model over every behavior's moves). "
        f"Stratified 5-fold and by object; mean ± sd over {len(learned)} seed(s); {where}. "
        "Not learned: fast-slow (every push moves the hand at 0.15 m/s).</p>",
        table_html(headers, rows),
        _adverb_figure(report, bars),
    )


def _adverb_figure(report, bars) -> str:
    """Per behavior and pair: each model's stratified accuracy against chance and the
    ceiling."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(max(6.0, 0.75 * len(bars) + 1), 3.8))
    x = range(len(bars))
    for k, (name, colour) in enumerate((("A48", "C0"), ("S", "C1"), ("S-all", "C2"))):
        ax.bar([i + (k - 1) * 0.27 for i in x], [b[2][name] for b in bars], 0.27,
               label=name, color=colour)  # fmt: skip
    ax.scatter(x, [b[1] for b in bars], marker="_", s=300, color="k", label="chance", zorder=3)
    ceilings = [(i, b[3]) for i, b in zip(x, bars, strict=True) if b[3] is not None]
    if ceilings:
        ax.scatter(*zip(*ceilings, strict=True), marker="v", color="C3", label="ceiling", zorder=3)
    ax.set_xticks(list(x), [b[0] for b in bars], fontsize=6, rotation=60, ha="right")
    ax.set_ylim(40, 101)
    ax.set_ylabel("accuracy % (stratified 5-fold)")
    ax.legend(fontsize=7, ncol=5, loc="lower center", bbox_to_anchor=(0.5, 1.0))
    return report.figure(fig, "adverbs", "Adverbs: each model against chance and the ceiling")


def novel(report) -> None:
    path = report.data / "novel.json"
    if not path.exists():
        text = "<p>No novel-object answers yet (the main job writes novel.json).</p>"
        report.section("Tables 4.7 and 4.9: novel objects", text)
        return
    novel = inputs.read(path, inputs.NovelFile)
    rows = []
    for entry in novel.objects:
        t = entry.targets
        cells = [entry.name, entry.truth.noun]
        for name in ("A48-NL", "A8-NL", "SNL"):
            cells.append(guess(t.get("noun", {}).get(name)))
        for pair in ("edgy-round", "short-tall", "thin-thick"):
            truth = entry.truth.adjectives.get(pair, "")
            guesses = [guess(t.get(pair, {}).get(n)) for n in ("A48-AL", "A8-AL", "SAL")]
            cells.append(f"{truth}: " + " / ".join(guesses))
        rows.append(cells)
    headers = ["object", "noun (truth)", "A48-NL", "A8-NL", "SNL",
               "edgy-round A48/A8/S", "short-tall A48/A8/S", "thin-thick A48/A8/S"]  # fmt: skip
    report.section(
        "Tables 4.7 and 4.9: objects the models never saw",
        "<p>Spawned from primitives not in the catalogue (and pybullet's duck mesh), "
        "perceived by the Kinect, classified by every model (confidence %). The thesis's "
        "eight novel objects are pictured only, so the rows cannot be matched one to one.</p>",
        table_html(headers, rows),
        *novel_affordances(novel),
    )


def novel_affordances(novel: inputs.NovelFile) -> list[str]:
    """The novel objects' predicted affordances checked by acting: per object and behavior
    the predicted effect, and the tutor's label where it differs; the totals beside the
    baseline that always guesses each behavior's most frequent effect."""
    acted = [e for e in novel.objects if e.affordances]
    if not acted:
        return []
    rows = []
    for entry in acted:
        cells = [entry.name]
        for behavior in BEHAVIORS:
            a = entry.affordances.get(behavior)
            if a is None:
                cells.append("")
            elif a.predicted == a.observed:
                cells.append(f"{a.predicted} ✓")
            else:
                cells.append(f"{a.predicted} (was {a.observed})")
        rows.append(cells)
    summary = novel.affordances
    per = summary.per_behavior
    counts = [("predicted right", "right")]
    if summary.majority is not None:
        counts.append(("most frequent effect", "majority"))
    for name, key in counts:
        rows.append([name, *(f"{getattr(per[b], key)}/{per[b].total}" if b in per else ""
                             for b in BEHAVIORS)])  # fmt: skip
    total = f"{summary.right} of {summary.total}"
    if summary.majority is not None:
        total += f" (always the behavior's most frequent effect: {summary.majority})"
    return [
        f"<p>Each novel object acted on once per behavior at the pose it was seen at: the "
        f"affordance predictors' effect against the tutor's label, {total}.</p>",
        table_html(["object", *BEHAVIORS], rows, "Predicted affordances of novel objects"),
    ]
