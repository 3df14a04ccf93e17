"""The report's language section: the grammar on the frozen corpus of sentences a person
might say to the robot (issue 43), per family and half, from the file
``benchmarks/bench_language.py --corpus --json data/language_corpus.json`` writes."""

from __future__ import annotations

from afford.report import inputs
from afford.report.benchmarks import not_measured

TITLE = "Talking to the robot: the language corpus"


def corpus_section(report) -> None:
    path = report.data / "language_corpus.json"
    if not path.exists():
        not_measured(report, TITLE, "bench_language.py --corpus --json data/language_corpus.json")
        return
    doc = inputs.read(path, inputs.LanguageCorpus)
    cells = {(r.half, r.family): r for r in doc.rows}
    families = sorted({f for _, f in cells if f != "all"}) + ["all"]
    rows = []
    for family in families:
        row = [family]
        for half in ("dev", "held_out"):
            r = cells.get((half, family))
            row += ["–", "–"] if r is None else [
                f"{r.right}/{r.sentences} ({100 * r.right / max(1, r.sentences):.1f} %)",
                f"{r.understood}/{r.meant}"]  # fmt: skip
        rows.append(row)
    report.section(
        TITLE,
        f"<p>{doc.sentences} sentences a person might say to the robot, each labelled with "
        "the meaning it should get or the refusal it should get, frozen before the grammar "
        f"grew and split once per family by seed {doc.split_seed} into a development half "
        "(the grammar grew on it) and a held-out half (measured only). Right: the labelled "
        "meaning, or the labelled refusal. The held-out half has been read in part while "
        "the grammar grew (docs/results.md says how): its figure is an optimistic estimate "
        f"of a fresh one. Bounds of issue 43: dev 97 %, held out 90 %. Measured "
        f"{doc.measured}: <code>{doc.command}</code>.</p>",
        report.table(
            ["family", "dev right", "dev understood", "held out right", "held out understood"],
            rows,
            "The grammar on the corpus",
        ),
    )
