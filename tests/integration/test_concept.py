"""The concept service over the real bus, on a small preset collected by the real workers:
learn, categories, prototypes, classify and categorise, bad requests, and the report."""

from __future__ import annotations

import json

import numpy as np
import pytest

from afford.report.build import Report
from bus_schema.errors import RpcError
from bus_schema.sim import EFFECTS
from core.motion import MOVES
from services.affordance.store import ExperienceStore
from services.common.client import Client, call
from tests.integration.experiment import collect

AFF = "icub/affordance/rpc"
CON = "icub/concept/rpc"

# each test collects interactions with the real workers first (30-90 s on 2 cores)
pytestmark = pytest.mark.timeout(600)


@pytest.fixture
def learned(stack, start_service, bus):
    """As on three hosts: the affordance service's data folder holds the store, the concept
    service and the CLI each have a folder of their own; they meet only on the bus."""
    env, path, _ = stack
    cli_dir, concept_dir = path.parent / "cli-host", path.parent / "concept-host"
    cli_env = dict(env, AFFORD_DATA_DIR=str(cli_dir))
    collect(
        cli_env, "--run", "c", "--objects", "4", "--placements", "2"
    )  # ball, box, cup, cylinder
    assert not (cli_dir / "experience.sqlite").exists()  # the collector records over the bus
    start_service("services.concept", "concept", AFFORD_DATA_DIR=concept_dir)
    with pytest.raises(RpcError) as info:  # nothing learned yet
        call(bus, CON, {"op": "categories"})
    assert info.value.code == "not_ready"
    call(bus, AFF, {"op": "train"}, timeout=300)
    call(bus, AFF, {"op": "evaluate"}, timeout=300)
    reply = call(bus, CON, {"op": "learn", "trials": 2, "epochs": 5}, timeout=600)
    assert (concept_dir / "models" / reply["model"]).exists()
    assert not (concept_dir / "experience.sqlite").exists()
    store = ExperienceStore(path)  # the test reads the affordance host's file to check
    items = [i for i in store.interactions("c") if not i.truth.unseen]
    store.close()
    return reply, items, path.parent, concept_dir


def test_learn_ask_refuse_and_report(learned, bus, tmp_path):
    """One collected preset serves every check (collecting costs ~40 s)."""
    ask(learned, bus)
    refuse(learned, bus)
    report(learned, bus, tmp_path)


def ask(learned, bus):
    reply, items, _, data_dir = learned
    assert reply["run"] == "c" and reply["counts"]["interactions"] == len(items)
    # the four types, and Type-I as printed (the ablation of METHOD.md's reading)
    assert set(reply["soms"]) == {"Type-0", "Type-I", "Type-II", "Type-III", "Type-I-sum"}
    for result in reply["soms"].values():
        assert 0 <= result["accuracy"] <= 100
    # the naming model of each target learned here: one of the four candidates, chosen by
    # the folds grouped by object, with its figure made without the fold it is scored on
    assert reply["naming"], reply["naming"]
    for target, chosen in reply["naming"].items():
        suffix = "NL" if target == "noun" else "AL"
        assert chosen["model"] in {f"A48-{suffix}", f"A8-{suffix}", f"S{suffix}", f"AS-{suffix}"}
        assert 0 <= chosen["held_out"] <= 100
    # the language feature helps (thesis 4.2.1): the best map with it beats Type-0
    with_language = max(reply["soms"][t]["accuracy"] for t in ("Type-I", "Type-II", "Type-III"))
    assert with_language >= reply["soms"]["Type-0"]["accuracy"]
    assert set(reply["distance_accuracy"]) == {"d_mm", "d_pm", "d_e"}
    assert (data_dir / "models" / reply["model"]).exists()
    # adverbs: each moving behavior's moves, the words from the stored pose series
    assert reply["adverbs"]["result"] == "learned", reply["adverbs"]  # or why skipped
    adverbs = reply["adverbs"]["behaviors"]
    assert set(adverbs) == {"push-left", "push-right", "push-forward", "pull"}, adverbs
    moves = {b: sum(i.behavior == b and i.label in MOVES for i in items) for b in adverbs}
    learned = 0
    for behavior, pairs in adverbs.items():
        for pair, row in pairs.items():
            assert row["n"] == moves[behavior] == sum(row["counts"].values()), (behavior, row)
            assert set(row["counts"]) <= set(pair.split("-"))
            assert row["result"] in ("learned", "skipped"), row
            if row["result"] == "learned":
                learned += 1
                for name in ("A48", "S", "S-all"):
                    score = row["models"][name]
                    assert 0 <= score["avg"] <= 100 and 0 <= score["by_object"] <= 100
            else:
                assert row["why"], row
    assert learned >= 1, adverbs

    categories = call(bus, CON, {"op": "categories"})["categories"]
    labels = {i.label for i in items}
    assert {c["name"] for c in categories} <= labels
    assert sum(c["size"] for c in categories) == len(items)
    for c in categories:
        assert set(c["prototype"]) >= {"position_xyz", "size_xyz", "presence"}
        assert all(set(v) <= set("0+-*") for v in c["prototype"].values())

    first = categories[0]["name"]
    proto = call(bus, CON, {"op": "prototype", "kind": "effect", "name": first})
    assert len(proto["means"]) == len(proto["features"]) == len(proto["string"])

    item = items[0]
    answer = call(bus, CON, {"op": "classify", "features": item.before.tolist()})
    assert answer["targets"]["noun"]["SNL"]["label"] in {"ball", "box", "cup", "cylinder"}
    for guesses in answer["targets"].values():
        for guess in guesses.values():
            assert 0 <= guess["confidence"] <= 1
            assert abs(sum(guess["probabilities"].values()) - 1) < 1e-6

    for distance in ("d_mm", "d_pm", "d_e"):
        got = call(bus, CON, {"op": "categorise", "effect": item.effect.tolist(),
                              "distance": distance})  # fmt: skip
        assert got["category"] in EFFECTS and set(got["distances"]) == {
            c["name"] for c in categories
        }
    # the exemplar distance finds an instance that is in the store at distance 0
    got = call(bus, CON, {"op": "categorise", "effect": item.effect.tolist(), "distance": "d_e"})
    assert min(got["distances"].values()) == pytest.approx(0.0, abs=1e-9)


def refuse(learned, bus):
    _, items, _, _ = learned
    n = len(items[0].before)
    cases = [
        ({"op": "classify", "features": [0.0] * (n - 1)}, "features"),
        ({"op": "categorise", "effect": [0.0] * n, "distance": "d_x"}, "distance"),
        ({"op": "categorise", "effect": [0.0] * 3}, "effect"),
        ({"op": "prototype", "kind": "adjective", "name": "wobbly"}, "name"),
        ({"op": "prototype", "kind": "colour", "name": "red"}, "kind"),
        ({"op": "learn", "trials": 0}, "trials"),
        ({"op": "learn", "run": "nope"}, "run"),
    ]
    for request, field in cases:
        with pytest.raises(RpcError) as info:
            call(bus, CON, request, timeout=30)
        assert info.value.field == field, (request, info.value)
    with pytest.raises(RpcError) as info:  # NaN anywhere is refused by the codec
        call(bus, CON, {"op": "classify", "features": [float("nan")] * n})
    assert info.value.code == "bad_request"
    assert call(bus, CON, {"op": "ping"})  # still serving


def write_plan_success(path):
    """A plan benchmark's JSON as bench_plan_success writes it, from three replies."""
    from afford.experiment.demo import plan_summary
    from afford.report import inputs
    from bus_schema.planner import ExecuteReply, TraceStep

    moved = "moved-left"
    step = TraceStep(behavior="push-left", planned=moved, observed=moved, label=moved,
                     predicted=[], before=[], after=[], replanned=False)  # fmt: skip
    won = ExecuteReply(success=True, steps=[step], replans=0, final=[])
    lost = ExecuteReply(success=False, steps=[], replans=0, final=[], reason="no plan (none found)")
    replies = [won, won, lost]
    doc = inputs.PlanSuccess(
        measured="2026-12-16",
        command="python benchmarks/bench_plan_success.py --goals 3",
        tolerance=0.06,
        reachable=[plan_summary("reachable_d_mm", replies, 3)],
        uniform=inputs.UniformGoals(
            n=3, oracle=2, runs=[plan_summary("uniform_d_mm", replies, 3, 2)]
        ),
    )
    inputs.write(path, doc)


def report(learned, bus, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    _, items, affordance_dir, concept_dir = learned
    # each service keeps its results in its own folder; the report, on a host of its own,
    # asks them over the bus: its folder holds only what the CLI's commands wrote
    assert list((affordance_dir / "models").glob("evaluation-*.json"))
    assert list((concept_dir / "models").glob("concept-*.json"))
    here = tmp_path / "report-host"
    here.mkdir()
    write_plan_success(here / "plan_success.json")
    odd = {"measured": "2026-12-17", "command": "python benchmarks/bench_odd_one_out.py",
           "naming": {"noun": "SNL", "adjective": "SAL"},
           "noun": {"right": 9, "scenes": 10, "chance": 0.25},
           "adjective": {"right": 8, "scenes": 10, "chance": 0.3},
           "all": {"right": 17, "scenes": 20, "chance": 0.275},
           "transcript": '$ afford ask "which one is the odd one out?"\nObject 2 ...'}  # fmt: skip
    (here / "odd_one_out_s.json").write_text(json.dumps(odd))
    index = Report(here, here / "report", Client(bus)).build()
    assert not (here / "models").exists()
    page = index.read_text()
    plans = page.split("Plan success (3.6, 4.4)</h2>")[1].split("<h2>")[0]
    assert "2/3 (67 %)" in plans and "of the oracle" in plans and "no plan 1" in plans
    game = page.split("The odd one out (5.1)</h2>")[1].split("<h2>")[0]
    assert "SNL / SAL" in game and "17/20 (85 %)" in game and "28 %" in game
    titles = ("Table 4.1", "Verb categories", "Table 4.2", "Table 4.4", "Table 4.8")
    for title in (*titles, "Relative adjectives (5.1)", "Adverbs (5.1)"):
        assert title in page
    assert "<p>Not learned:" not in page.split("Adverbs (5.1)</h2>")[1].split("<h2>")[0]
    pngs = ("labels.png", "confusion.png", "som.png", "prototypes.png", "costs.png")
    pngs += ("placements.png", "relief.png", "kinect.png", "adverbs.png")
    for png in pngs:
        assert (here / "report" / png).stat().st_size > 1000
    for title in ("Where each behavior was tried", "ReliefF by feature family", "Provenance"):
        assert title in page
    assert "box(es) drawn" in page and "0 box(es) drawn" not in page  # the Kinect frame's
    images = page.count("<img ")
    tables = page.count("</table>")
    csvs = sorted(p.name for p in (here / "report").glob("table-*.csv"))
    assert len(csvs) == tables and f'href="{csvs[-1]}"' in page  # every table as CSV
    assert browser_check(index) == f"images {images}, broken 0: "
    broken = here / "report" / "relief.png"  # a broken image is found
    broken.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 8)  # a header, then junk
    assert browser_check(index) == f"images {images}, broken 1: relief.png"
    assert "99.9" in page  # the thesis's Type-II figure beside ours
    # Table 4.3's layout: one instance per category, each distance marks exactly one nearest
    table = page.split("Table 4.3&#x27;s layout")[1].split("</table>")[0]
    rows = table.split("<tr>")[2:]
    assert rows and all(row.count("\u25c0") == 1 for row in rows)
    assert np.isfinite(float(page.split("Type-II</td><td>")[1].split("<")[0].split()[0]))


def browser_check(index) -> str:
    """What headless Chromium (Debian's package) finds of the report's images once the page
    has loaded (the page's own #image-check line), and a screenshot beside the page."""
    import re
    import shutil
    import subprocess

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    assert chromium, "chromium (Debian's package) is needed: scripts/setup.sh installs it"
    flags = [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars"]
    dom = subprocess.run(
        [*flags, "--virtual-time-budget=15000", "--dump-dom", index.as_uri()],
        capture_output=True, text=True, timeout=180,
    )  # fmt: skip
    found = re.search(r'id="image-check">([^<]*)<', dom.stdout)
    assert found, dom.stdout[-500:] + dom.stderr[-2000:]
    shot = index.parent / "screenshot.png"
    subprocess.run(
        [*flags, f"--screenshot={shot}", "--window-size=1300,2600", index.as_uri()],
        capture_output=True, timeout=180,
    )  # fmt: skip
    assert shot.stat().st_size > 10_000, "no screenshot"
    return found.group(1)
