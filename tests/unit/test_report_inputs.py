"""The report's input files are Structs (afford/report/inputs.py): what a writer writes the
report reads back, a file of another shape is refused naming the file and the field, and
no report module reads a data file by string key."""

from __future__ import annotations

import ast
import json
import re
import subprocess
import sys

import pytest

from afford.report import benchmarks, inputs
from afford.report import words as report_words
from tests.procs import REPO


class _Page:
    """The little of ``build.Report`` a section needs: its data folder and its sections."""

    def __init__(self, data):
        self.data, self.sections = data, []

    def section(self, title, *parts):
        self.sections.append((title, "".join(parts)))

    def table(self, headers, rows, caption=""):
        from afford.report.html import table_html

        return table_html(headers, rows, caption)


def _repeatability() -> inputs.LabelRepeatability:
    return inputs.LabelRepeatability(
        placements=60,
        seed=1,
        directions=4,
        repeatability={"push-left": 98.3, "pull": 100.0},
        labels={"push-left": {"moved-left": 50, "no-change": 10}},
        flips=[["push-left", "box-small", "moved-left", "no-change", 1]],
        adverbs={"push-left": {"near-far": 90.0}},
    )


def test_what_a_writer_writes_the_report_reads_back(tmp_path):
    path = tmp_path / "label_repeatability.json"
    inputs.write(path, _repeatability())
    back = inputs.read(path, inputs.LabelRepeatability)
    assert back == _repeatability()
    assert not list(tmp_path.glob("*.tmp"))  # written whole, the temporary file renamed


def test_a_renamed_field_is_refused_naming_the_file_and_the_field(tmp_path):
    path = tmp_path / "label_repeatability.json"
    inputs.write(path, _repeatability())
    doc = json.loads(path.read_text())
    doc["repeatabilty"] = doc.pop("repeatability")  # a writer's typo
    path.write_text(json.dumps(doc))
    with pytest.raises(inputs.BadFile) as info:
        inputs.read(path, inputs.LabelRepeatability)
    assert str(path) in str(info.value) and "`repeatability`" in str(info.value)
    path.write_text("{not json")
    with pytest.raises(inputs.BadFile, match="not JSON"):
        inputs.read(path, inputs.LabelRepeatability)


def test_a_word_off_its_list_in_a_file_is_refused(tmp_path):
    path = tmp_path / "label_repeatability.json"
    inputs.write(path, _repeatability())
    path.write_text(path.read_text().replace('"moved-left"', '"moved-sideways"', 1))
    with pytest.raises(inputs.BadFile, match="moved-sideways"):
        inputs.read(path, inputs.LabelRepeatability)


def test_the_benchmark_sections_read_their_files(tmp_path):
    inputs.write(
        tmp_path / "names_a.json",
        inputs.NamesKept(
            measured="2026-12-24", command="bench", unmoved=inputs.Kept(kept=9, of=10)
        ),
    )
    inputs.write(
        tmp_path / "odd_one_out_a.json",
        inputs.OddOneOutRuns(naming={"noun": "SNL", "adjective": "SAL"},
                             all=inputs.OddOneOutScore(right=17, scenes=20, chance=0.275)),
    )  # fmt: skip
    page = _Page(tmp_path)
    benchmarks.names_kept(page)
    benchmarks.odd_one_out(page)
    names, odd = (body for _, body in page.sections)
    assert "9/10 (90.0 %)" in names and "2026-12-24" in names
    assert "SNL / SAL" in odd and "17/20 (85 %)" in odd and "28 %" in odd
    (tmp_path / "plan_success.json").write_text('{"reachable": [{"name": "x"}]}')
    with pytest.raises(inputs.BadFile, match=r"plan_success.json.*`wins`"):
        benchmarks.plan_success(page)


def test_the_novel_section_reads_novel_json(tmp_path):
    body = {"shape": "box", "size": [0.03, 0.03, 0.03]}
    doc = {
        "objects": [
            {
                "name": "box-die",
                "spec": {"x": -0.3, "y": 0.0, "yaw": 0.3, "body": body},
                "truth": {"noun": "box", "adjectives": {"edgy-round": "edgy"}},
                "targets": {
                    "noun": {"SNL": {"label": "box", "confidence": 0.9, "probabilities": {}}}
                },
                "a8": [0.0] * 8,
                "affordances": {
                    "pull": {"predicted": "pulled", "probability": 0.8, "observed": "pulled"}
                },
            }
        ],
        "affordances": {
            "right": 1, "total": 1, "majority": 0,
            "per_behavior": {"pull": {"right": 1, "total": 1, "majority": 0}},
        },
    }  # fmt: skip
    (tmp_path / "novel.json").write_text(json.dumps(doc))
    page = _Page(tmp_path)
    report_words.novel(page)
    ((_, text),) = page.sections
    assert "box-die" in text and "box (90 %)" in text and "pulled ✓" in text
    assert "1 of 1 (always the behavior's most frequent effect: 0)" in text


def test_no_report_module_reads_a_data_file_by_string_key():
    """The report's modules decode their files with ``inputs.read``: no ``json.loads`` of a
    file outside the thesis's own figures (the spec's asset)."""
    loads = []
    for path in sorted((REPO / "afford" / "report").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "attr", "") in ("loads", "load"):
                if getattr(node.func.value, "id", "") == "json":
                    loads.append((path.name, ast.unparse(node.args[0])))
    # THESIS: the spec's figures (thesis_figures.json), read as the spec has them
    assert loads == [("build.py", "THESIS.read_text()")]


def test_the_language_section_reads_the_corpus_figures(tmp_path):
    from afford.report import language

    page = _Page(tmp_path)
    language.corpus_section(page)  # no file yet: the command that makes it
    assert "bench_language.py --corpus --json" in page.sections[0][1]
    out = tmp_path / "language_corpus.json"
    bench = [sys.executable, "benchmarks/bench_language.py", "--corpus", "--json", str(out)]
    subprocess.run(bench, check=True, capture_output=True, cwd=REPO)
    page = _Page(tmp_path)
    language.corpus_section(page)
    ((title, body),) = page.sections
    assert title.startswith("Talking to the robot") and "356 sentences" in body
    assert "seed 20261224" in body and "development now" in body
    for family in ("place", "memory", "refuse", "all"):
        assert f"<td>{family}</td>" in body, family
    assert re.search(r"<td>\d+/182 \(\d+\.\d %\)</td>", body)  # each half's size
    assert re.search(r"<td>\d+/174 \(\d+\.\d %\)</td>", body)
    second = tmp_path / "language_corpus_2.json"  # the second set: its own table beside
    subprocess.run([*bench, "--set", "2", "--json", str(second)], check=True,
                   capture_output=True, cwd=REPO)  # fmt: skip
    page = _Page(tmp_path)
    language.corpus_section(page)
    ((_, body),) = page.sections
    assert "Set 1: 356 sentences" in body and "Set 2: 216 sentences" in body
    assert "seed 20261225" in body and "the fresh measure" in body
    assert re.search(r"<td>\d+/107 \(\d+\.\d %\)</td>", body)
