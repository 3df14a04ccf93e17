"""The report's language section: the grammar on the frozen corpus of sentences a person
might say to the robot (issue 43), per family and half, from the file
``benchmarks/bench_language.py --corpus --json data/language_corpus.json`` writes."""

from __future__ import annotations

from afford.report import inputs
from afford.report.benchmarks import not_measured

TITLE = "Talking to the robot: the language corpus"


#: the corpus's sets (services.language.corpus.SETS) and what each one's held-out half is
SETS = {
    1: ("language_corpus.json", "The held-out half has been read while the grammar grew, and "
        "on 2026-12-25 the grammar grew on its misses (docs/results.md says how): it is "
        "development now, not a measure."),
    2: ("language_corpus_2.json", "Written and frozen on 2026-12-25, after the first set's "
        "held-out half had been read, by a writer who had read the grammar; its held-out "
        "half's misses were never printed: the fresh measure."),
}  # fmt: skip


def corpus_section(report) -> None:
    found = [(k, report.data / name, said) for k, (name, said) in SETS.items()]
    if not any(path.exists() for _, path, _ in found):
        not_measured(report, TITLE, "bench_language.py --corpus --json data/language_corpus.json"
                     " (and --set 2 --json data/language_corpus_2.json)")  # fmt: skip
        return
    parts = []
    for which, path, said in found:
        if path.exists():
            parts += _one_set(report, which, inputs.read(path, inputs.LanguageCorpus), said)
    report.section(TITLE, *parts)


def _one_set(report, which: int, doc, said: str) -> list[str]:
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
    return [
        f"<p>Set {which}: {doc.sentences} sentences a person might say to the robot, each "
        "labelled with the meaning it should get or the refusal it should get, frozen "
        f"before the grammar read them and split once per family by seed {doc.split_seed} "
        "into a development half (the grammar grew on it) and a held-out half. Right: the "
        f"labelled meaning, or the labelled refusal. {said} Bounds of issue 43: dev 97 %, "
        f"held out 90 %. Measured {doc.measured}: <code>{doc.command}</code>.</p>",
        report.table(
            ["family", "dev right", "dev understood", "held out right", "held out understood"],
            rows,
            f"The grammar on set {which}",
        ),
    ]
