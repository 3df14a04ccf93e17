"""The report's language section: the grammar on the frozen corpus of sentences a person
might say to the robot (issue 43), per family and half, scored when the report is built
(``services.language.corpus``: no stack needed; ``benchmarks/bench_language.py --corpus``
prints the same figures)."""

from __future__ import annotations

from services.language import corpus
from services.language.grammar import parse


def corpus_section(report) -> None:
    book = corpus.load()
    counts = corpus.tally(corpus.score(s, parse) for s in book.sentences)
    families = sorted({f for _, f in counts if f != "all"}) + ["all"]
    rows = []
    for family in families:
        row = [family]
        for half in ("dev", "held_out"):
            c = counts[(half, family)]
            right = c["right"] + c["refused_right"]
            meant = c["right"] + c["wrong_meaning"] + c["missed"]
            row += [f"{right}/{c.total()} ({100 * right / max(1, c.total()):.1f} %)",
                    f"{meant - c['missed']}/{meant}"]  # fmt: skip
        rows.append(row)
    report.section(
        "Talking to the robot: the language corpus",
        f"<p>{len(book.sentences)} sentences a person might say to the robot, each labelled "
        "with the meaning it should get or the refusal it should get, frozen before the "
        f"grammar grew and split once per family by seed {book.split_seed} into a "
        "development half (the grammar grew on it) and a held-out half (measured only). "
        "Right: the labelled meaning, or the labelled refusal. The held-out half has been "
        "read in part while the grammar grew (docs/results.md says how): its figure is an "
        "optimistic estimate of a fresh one. Bounds of issue 43: dev 97 %, held out 90 %.</p>",
        report.table(
            ["family", "dev right", "dev understood", "held out right", "held out understood"],
            rows,
            "The grammar on the corpus (python benchmarks/bench_language.py --corpus)",
        ),
    )
