"""How long the language service takes to answer, on a fresh and on an unchanged scene; or
(``--corpus``) how much of the frozen corpus the grammar understands.

    afford up && python benchmarks/bench_language.py [--repeats 10]
    python benchmarks/bench_language.py --corpus [--set 2] [--misses [--held-out-misses]] [--json F]
    afford up && python benchmarks/bench_language.py --timing

``--corpus`` needs no stack: every sentence of ``tests/fixtures/language_corpus.json`` is
parsed by the grammar (``services.language.grammar.parse``) and scored against its label
(``services.language.corpus``). Prints per half (dev, held_out) and family: understood (a
meaning given where one is labelled), right meaning, refused correctly (of those labelled to
be refused); ``--misses`` lists the development half's sentences not scored right, with what
the grammar gave (``--held-out-misses`` the held-out half's too: a held-out miss read while the
grammar grows is no longer held out, so that is for after the fact).

Needs a stack with learned models (`afford collect`, `afford learn`). Three catalogue
objects are put on the table; each question is asked once on a changed scene (object 1
moved a few mm: perception looks at the table, a snapshot) and then ``repeats`` times on
the unchanged scene (the service reuses its last look). Prints the seconds of each as
``name value unit`` lines (the median of the repeats, and their maximum). With ``--timing``,
every sentence of both corpus sets that moves nothing (acts, moves, effects, undo and again
are the robot's time) is asked in turn, one in five on a table nudged so it is looked at
afresh: the median, p95 and maximum, and the five slowest sentences.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from afford.experiment.novel import calibrated_worker  # noqa: E402
from afford.stack.launcher import LauncherConfig  # noqa: E402
from services.common.bus import close_session, open_session  # noqa: E402
from services.common.client import Client  # noqa: E402
from services.common.config import load_config  # noqa: E402

SCENE = (("box-cube", -0.30, -0.15), ("ball-tennis", -0.30, 0.0), ("cylinder-can", -0.30, 0.15))
QUESTIONS = (
    "what is object 1?",
    "which objects are round?",
    "what happens if i push object 3 left?",
)


def corpus_figures(misses: bool, held_out: bool = False, json_path: str = "", which: int = 1
                   ) -> int:  # fmt: skip
    """The grammar on one set of the frozen corpus: per half and family, ``name value unit``
    lines."""
    from services.language import corpus
    from services.language.grammar import parse

    book = corpus.load(corpus.SETS[which])
    scored = [corpus.score(s, parse) for s in book.sentences]
    counts = corpus.tally(scored)
    print(f"corpus_set {which}: {corpus.SETS[which].name}, frozen {book.frozen}")
    print(f"corpus_sentences {len(book.sentences)} (split seed {book.split_seed})")
    for half, family in sorted(counts, key=lambda k: (k[0], k[1] != "all", k[1])):
        c = counts[(half, family)]
        meant = c["right"] + c["wrong_meaning"] + c["missed"]
        refusals = c["refused_right"] + c["refused_wrong"] + c["accepted"]
        right = c["right"] + c["refused_right"]
        print(
            f"corpus_{half}_{family} {100 * right / c.total():.1f} % right of {c.total()}"
            f" (understood {meant - c['missed']}/{meant}, right meaning {c['right']}/{meant},"
            f" refused correctly {c['refused_right']}/{refusals})"
        )
    if json_path:  # for the report's section (afford.report.language)
        from afford.report import inputs

        rows = []
        for (half, family), c in sorted(counts.items()):
            meant = c["right"] + c["wrong_meaning"] + c["missed"]
            rows.append(inputs.CorpusRow(
                half=half, family=family, right=c["right"] + c["refused_right"],
                sentences=c.total(), understood=meant - c["missed"], meant=meant))  # fmt: skip
        command = "python benchmarks/bench_language.py --corpus"
        command += f" --set {which}" if which != 1 else ""
        doc = inputs.LanguageCorpus(measured=time.strftime("%Y-%m-%d"), command=command,
                                    sentences=len(book.sentences), split_seed=book.split_seed,
                                    rows=rows)  # fmt: skip
        inputs.write(Path(json_path), doc)
        print(f"corpus_json {json_path}")
    if misses:
        for s in scored:
            if not s.ok and (held_out or s.sentence.half == "dev"):
                print(f"miss [{s.sentence.half} {s.sentence.family}] {s.outcome}: "
                      f"{s.sentence.text[:80]!r} -> {s.got[:160]}")  # fmt: skip
    return 0


#: kinds that move something (the robot's and the planner's time, not the language's)
ACTING = {"act", "move", "effect", "undo", "again"}


def corpus_timing(sim, language) -> int:
    """Every sentence of both corpus sets whose clauses move nothing (or that the grammar
    refuses), asked in file order on the three objects; before every fifth the table is
    nudged (object 1 by 3 mm), so that ask looks at it afresh (a perception snapshot)."""
    from services.language import corpus
    from services.language.grammar import NotUnderstood, UnknownWords, parse

    asked: list[tuple[float, bool, str]] = []
    texts = [s.text for k in sorted(corpus.SETS) for s in corpus.load(corpus.SETS[k]).sentences]
    for text in texts:
        try:
            kinds = {m.kind for m in parse(text)}
        except (NotUnderstood, UnknownWords):  # refused by the grammar: answered, timed
            kinds = set()
        if kinds & ACTING:
            continue
        fresh = len(asked) % 5 == 0
        if fresh:
            sim.place(object=1, x=-0.30 + 0.003 * (len(asked) % 2), y=SCENE[0][2])
            sim.settle(max_time=2.0)
        started = time.perf_counter()
        language.ask(text=text, timeout=120)
        asked.append((time.perf_counter() - started, fresh, text))
    for name, rows in (("all", asked), ("fresh_scene", [a for a in asked if a[1]])):
        times = sorted(t for t, _, _ in rows)
        p95 = times[min(len(times) - 1, int(0.95 * len(times)))]
        print(f"corpus_ask_{name}_n {len(times)}")
        print(f"corpus_ask_{name}_median {statistics.median(times):.3f} s")
        print(f"corpus_ask_{name}_p95 {p95:.3f} s")
        print(f"corpus_ask_{name}_max {times[-1]:.3f} s")
    for t, fresh, text in sorted(asked, reverse=True)[:5]:
        print(f"slowest {t:.3f} s{' (fresh scene)' if fresh else ''}: {text!r}")
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--corpus", action="store_true", help="the grammar on the corpus")
    parser.add_argument(
        "--misses", action="store_true", help="with --corpus: list the development half's misses"
    )
    parser.add_argument(
        "--held-out-misses",
        action="store_true",
        help="with --misses: the held-out half's too (after the fact)",
    )
    parser.add_argument(
        "--json", default="", help="with --corpus: write the figures here (the report reads "
        "data/language_corpus.json)",
    )  # fmt: skip
    parser.add_argument(
        "--set", type=int, choices=(1, 2), default=1, help="with --corpus: which set "
        "(services.language.corpus.SETS; 2: written after set 1's held-out half was read)",
    )  # fmt: skip
    parser.add_argument(
        "--timing", action="store_true", help="on a stack: every sentence of both sets that "
        "moves nothing, asked and timed",
    )  # fmt: skip
    args = parser.parse_args()
    if args.corpus:
        return corpus_figures(args.misses, args.held_out_misses, args.json, args.set)
    config = load_config(LauncherConfig, "launcher")
    session = open_session(config.router)
    try:
        instance = calibrated_worker(session, config)
        bus = Client(session, config.robot)
        sim, language = bus.of(instance).sim, bus.language
        sim.reset(seed=0)
        for name, x, y in SCENE:
            sim.spawn(name=name, x=x, y=y)
        sim.settle(max_time=2.0)
        if args.timing:
            return corpus_timing(sim, language)
        for k, question in enumerate(QUESTIONS):
            # a new scene for the first ask: object 1 moved by a few mm (the service keys its
            # last look on the objects' poses)
            sim.place(object=1, x=-0.30 + 0.003 * (k + 1), y=SCENE[0][2])
            sim.settle(max_time=2.0)
            started = time.perf_counter()
            first = language.ask(text=question, timeout=120)
            fresh = time.perf_counter() - started
            times = []
            for _ in range(args.repeats):
                started = time.perf_counter()
                again = language.ask(text=question, timeout=120)
                times.append(time.perf_counter() - started)
                if again.answer != first.answer:
                    print(f"answer changed on an unchanged scene: {question!r}", file=sys.stderr)
                    return 1
            tag = "_".join(question.strip("?").split()[:2] + question.strip("?").split()[-1:])
            print(f"ask_{tag}_fresh_scene {fresh:.3f} s ({first.status}: {first.answer!r})")
            print(f"ask_{tag}_unchanged_median {statistics.median(times):.3f} s")
            print(f"ask_{tag}_unchanged_max {max(times):.3f} s")
    finally:
        close_session(session, config.close_timeout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
