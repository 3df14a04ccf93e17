"""The planner and the language service over the whole real stack, on a small preset the
real workers collect once for the module: plans, execution with a re-plan forced by
moving the object by hand mid-plan, every question and command form, unknown words,
ambiguity, a sentence mixing a question and a command, and bad requests."""

from __future__ import annotations

import json
import os
import threading

import msgpack
import msgspec
import numpy as np
import pytest

from bus_schema.errors import RpcError
from bus_schema.sim import BEHAVIORS, EFFECTS, TOOL_BEHAVIORS
from core.features import LAYOUT
from services.common.client import Client, call
from tests.conftest import Services
from tests.integration.experiment import collect
from tests.procs import REPO

SIM, PLAN, LANG = "icub/sim/rpc", "icub/planner/rpc", "icub/language/rpc"

# The module's stack (8 services, a preset collected, trained and learned) takes a few
# minutes to build, in the first test's setup: more than the suite's 120 s per test.
pytestmark = pytest.mark.timeout(900)


# What every state of the stack answers to a valid request of every op (the every-state
# test below): filled in while the module's stack is built.
STATES: dict[str, dict[tuple[str, str], tuple[str, str]]] = {}


def every_op(bus, learn: bool = False) -> dict[tuple[str, str], tuple[str, str]]:
    """A valid request to every op of every RPC port, on a table with one box: (port, op)
    -> ("ok", "") or (error code, message). ``learn``: train and learn too (only where
    they cannot succeed: they would replace the models the later tests use)."""
    out = {}

    def send(key: str, request: dict) -> None:
        try:
            call(bus, key, request, timeout=600)
            out[(key, request["op"])] = ("ok", "")
        except RpcError as exc:
            out[(key, request["op"])] = (exc.code, exc.message)

    call(bus, SIM, {"op": "reset", "seed": 5})
    send("icub/calibration/rpc", {"op": "calibrate"})  # on a clear table, arms parked
    oid = call(bus, SIM, {"op": "spawn", "name": "box-cube", "x": -0.30, "y": 0.0})["object"]["id"]
    pole = call(bus, SIM, {"op": "spawn", "name": "cylinder-pole", "x": -0.2, "y": 0.36})["object"]
    call(bus, SIM, {"op": "settle", "max_time": 2.0})
    n = len(LAYOUT)
    offset = {"kind": "offset", "dy": 0.05}
    requests = {
        "icub/router/rpc": [{"op": "info"}],
        SIM: [
            {"op": "objects"}, {"op": "state"}, {"op": "catalogue"}, {"op": "placements"},
            {"op": "place", "object": oid, "x": -0.30, "y": 0.02},
            {"op": "act", "behavior": "push-left", "object": oid}, {"op": "settle"},
            {"op": "tool_act", "behavior": "tool-push-right", "object": oid, "tool": pole["id"]},
            {"op": "reach", "hand": "r", "x": -0.30, "y": 0.15, "z": 0.10},
        ],
        "icub/kinect/rpc": [
            {"op": "grab"},
            {"op": "move_camera", "eye": [-1.0, 0.0, 0.45], "target": [-0.3, 0.0, -0.05]},
        ],
        "icub/calibration/rpc": [],
        "icub/perception/rpc": [{"op": "snapshot", "frames": 1}, {"op": "reset_tracks"}],
        "icub/affordance/rpc": [
            {"op": "runs"}, {"op": "keys"}, {"op": "interactions", "limit": 5}, {"op": "info"},
            {"op": "predict", "features": [0.0] * n}, {"op": "evaluate", "folds": 2},
            {"op": "predict_many", "features": [[0.0] * n, [0.5] * n]},
            {"op": "predict_tools", "features": [0.0] * n, "tool": [0.5] * n},
            {"op": "begin_run", "run": "p", "layout": LAYOUT},
            {"op": "record", "run": "nope", "interaction": {
                "object": "box-cube", "placement": 0, "behavior": "pull", "seed": 0,
                "label": "pulled", "before": [0.0] * n, "after": [0.0] * n, "truth": {},
                "samples": {"dtype": "float64", "shape": [0, 8], "data": b""}}},
            *([{"op": "train"}] if learn else []),
        ],
        "icub/concept/rpc": [
            {"op": "categories"}, {"op": "prototype", "kind": "effect", "name": "moved-left"},
            {"op": "classify", "features": [0.0] * n}, {"op": "categorise", "effect": [0.0] * n},
            {"op": "compare", "a": [0.0] * n, "b": [0.0] * n, "adjective": "tall"},
            {"op": "adverbs", "features": [0.0] * n, "behavior": "push-left"},
            *([{"op": "learn", "trials": 1, "epochs": 1}] if learn else []),
        ],
        PLAN: [{"op": "plan", "goal": offset, "object": oid},
               {"op": "execute", "goal": offset, "object": oid, "max_replans": 0}],
        LANG: [{"op": "ask", "text": "what is object 1?"}, {"op": "odd_one_out"}],
    }  # fmt: skip
    for key, ops in requests.items():
        for request in [*ops, {"op": "help"}, {"op": "ping"}, {"op": "stats"}]:
            send(key, request)
    call(bus, SIM, {"op": "reset", "seed": 5})
    return out


@pytest.fixture(scope="module")
def stack(module_router, module_bus, tmp_path_factory):
    data = tmp_path_factory.mktemp("pipeline")
    services = Services(module_router, module_bus)
    try:
        services.start_stack(data)
        env = dict(os.environ, PYTHONPATH=str(REPO), AFFORD_DATA_DIR=str(data), **module_router.env)
        STATES["fresh"] = every_op(module_bus, learn=True)  # an empty data folder
        collect(env, "--run", "p", "--objects", "4", "--placements", "2")
        STATES["collected"] = every_op(module_bus)  # nothing learned yet
        call(module_bus, "icub/affordance/rpc", {"op": "train"}, timeout=600)
        call(module_bus, "icub/concept/rpc", {"op": "learn", "trials": 2, "epochs": 5}, timeout=900)
        # the pushes with a held tool: their own run (p-tools) and predictor, collected after
        # a grasp left the arm up holding a box (before the markers: the collection's
        # calibration must clear the table first)
        (box,) = table(module_bus, ("box-cube-small", -0.30, 0.10))
        call(module_bus, SIM, {"op": "act", "behavior": "top-grasp", "object": box}, timeout=120)
        collect(env, "--run", "p", "--tools", "--objects", "4", "--placements", "2")
        call(module_bus, "icub/affordance/rpc", {"op": "train", "run": "p-tools"}, timeout=600)
        STATES["learned"] = every_op(module_bus)
        yield module_bus
    finally:
        failures = services.stop_all()
        assert not failures, "\n".join(failures)


def test_every_op_answers_clearly_in_every_state(stack):
    """Fresh, collected, learned: no reply is ever ``internal``; each refusal says what is
    missing and which command or op provides it; once learned every op answers."""
    hints = ("afford ", "`", "calibrat", "collect", "learn", "train")
    for state, replies in STATES.items():
        assert len(replies) >= 40, (state, len(replies))
        for (key, op), (code, message) in replies.items():
            where = f"{state}: {key} {op}: {code}: {message}"
            assert code != "internal", where
            if code == "not_ready":
                assert any(h in message for h in hints), where
            if (key, op) != ("icub/affordance/rpc", "record"):  # to an unknown run, on purpose
                assert code != "not_found" or state != "learned", where
    fresh, collected, learned = (STATES[s] for s in ("fresh", "collected", "learned"))
    assert fresh[("icub/affordance/rpc", "train")][0] == "not_ready"  # nothing collected
    assert fresh[("icub/concept/rpc", "learn")][0] == "not_ready"
    assert fresh[("icub/concept/rpc", "categories")][0] == "not_ready"
    assert collected[("icub/affordance/rpc", "keys")][0] == "ok"
    assert collected[("icub/concept/rpc", "classify")][0] == "not_ready"  # not learned yet
    assert collected[("icub/affordance/rpc", "predict_tools")][0] == "not_ready"  # no tool run
    assert fresh[(SIM, "tool_act")][0] == "ok"  # the simulator needs no model
    assert learned[("icub/affordance/rpc", "record")][0] == "not_found"  # the run "nope"
    assert learned[(LANG, "odd_one_out")][0] == "conflict"  # one box: 3 are needed
    not_ok = {k: v for k, v in learned.items() if v[0] != "ok"}
    assert set(not_ok) == {("icub/affordance/rpc", "record"), (LANG, "odd_one_out")}, not_ok


def table(bus, *objects):
    """A reset table with catalogue objects at (x, y); returns their ids."""
    call(bus, SIM, {"op": "reset", "seed": 3})
    ids = []
    for name, x, y in objects:
        ids.append(call(bus, SIM, {"op": "spawn", "name": name, "x": x, "y": y})["object"]["id"])
    call(bus, SIM, {"op": "settle", "max_time": 2.0})
    return ids


def ask(bus, text):
    return call(bus, LANG, {"op": "ask", "text": text}, timeout=600)


# --- planner --------------------------------------------------------------------------------


def test_plan_returns_a_path_with_predicted_states(stack):
    (oid,) = table(stack, ("box-cube", -0.30, -0.05))
    reply = call(stack, PLAN, {"op": "plan", "goal": {"kind": "offset", "dy": 0.15}}, timeout=120)
    assert reply["start"][0] == pytest.approx(-0.30, abs=0.02)
    if reply["found"]:
        assert 1 <= len(reply["steps"]) <= 5
        last = reply["steps"][-1]["position"]
        assert abs(last[1] - (reply["start"][1] + 0.15)) <= 0.04 + 1e-9
        assert 0 < reply["probability"] <= 1
    else:
        assert reply["reason"]
    for distance in ("d_pm", "d_e"):
        other = call(
            stack,
            PLAN,
            {"op": "plan", "distance": distance, "goal": {"kind": "offset", "dy": 0.15}},
            timeout=120,
        )
        assert other["found"] or other["reason"]


def test_execute_replans_when_the_object_is_moved_by_hand(stack):
    (oid,) = table(stack, ("box-cube", -0.30, -0.05))
    events, moved, finished = [], threading.Event(), threading.Event()

    def on_progress(sample):
        message = msgpack.unpackb(sample.payload.to_bytes())
        events.append(message)
        if message["done"]:
            finished.set()
        if message["step"] == 1 and not message["done"] and not moved.is_set():
            moved.set()  # the surprise: someone moves the object during the pause, 10 cm
            # behind where it started (the goal is 30 cm ahead: two pushes, so the goal does
            # not hold after the first), far from wherever the first step took it
            call(stack, SIM, {"op": "place", "object": oid, "x": -0.36, "y": -0.15})

    sub = stack.declare_subscriber("icub/planner/progress", on_progress)
    try:
        reply = call(
            stack,
            PLAN,
            {
                "op": "execute",
                # d_pm: this small preset's prototypes mark most features of every move '*',
                # which d_mm leaves out of the ranking; the re-plan is what is tested here
                "distance": "d_pm",
                "goal": {"kind": "offset", "dy": 0.30, "tolerance": 0.06},
                "pause": 2.0,
                "max_replans": 2,
                "min_probability": 0.05,
            },
            timeout=600,
        )
        # the last progress event and the reply travel apart (a publication, a query's
        # reply): under a busy CPU the event lands after the reply; 10 s is ample for it
        assert finished.wait(10), events[-1:]
    finally:
        sub.undeclare()
    if not reply["steps"]:
        pytest.fail(f"the planner found no first step to execute: {reply['reason']}")
    assert moved.is_set() and reply["replans"] >= 1
    first = reply["steps"][0]
    assert first["planned"] and first["observed"] and first["label"]
    if len(reply["steps"]) > 1:
        assert reply["steps"][1]["replanned"], reply
        assert reply["steps"][1]["before"][0] == pytest.approx(-0.36, abs=0.03)
    assert events[-1]["done"] and events[-1]["success"] == reply["success"]
    assert reply["success"] or reply["reason"]


def test_planner_refuses_impossible_and_bad_goals(stack):
    table(stack, ("box-cube", -0.30, -0.05), ("ball-tennis", -0.30, 0.10))
    cases = [
        ({"op": "plan", "object": 1, "goal": {"kind": "position", "x": -0.3, "y": 0.9}}, "goal"),
        ({"op": "plan", "goal": {"kind": "offset", "dy": 0.1}}, "object"),  # two on the table
        ({"op": "plan", "object": 9, "goal": {"kind": "offset"}}, "object"),
        ({"op": "plan", "object": 1, "goal": {"kind": "teleport"}}, "goal.kind"),
        (
            {"op": "plan", "object": 1, "goal": {"kind": "effect", "effect": "flying"}},
            "goal.effect",
        ),
        ({"op": "plan", "object": 1, "distance": "d_x", "goal": {"kind": "offset"}}, "distance"),
        ({"op": "plan", "object": 1, "max_depth": 9, "goal": {"kind": "offset"}}, "max_depth"),
    ]
    for request, field in cases:
        with pytest.raises(RpcError) as info:
            call(stack, PLAN, request, timeout=60)
        assert info.value.field == field, (request, info.value)
    with pytest.raises(RpcError) as info:
        call(
            stack,
            PLAN,
            {"op": "plan", "object": 1, "goal": {"kind": "position", "x": float("nan"), "y": 0.0}},
        )
    assert info.value.code == "bad_request"


# --- language -------------------------------------------------------------------------------


def test_questions(stack):
    table(stack, ("cylinder-can", -0.30, 0.0))
    what = ask(stack, "What is object 1?")
    assert what["status"] == "ok" and what["answer"].startswith("Object 1 is"), what
    assert "%" in what["answer"]
    noun = what["clauses"][0]["answer"].split("(")[1].split()[0]
    tall = ask(stack, "is object 1 tall?")
    assert tall["status"] == "ok" and tall["answer"].split(":")[0] in ("Yes", "No")
    round_ = ask(stack, f"is the {noun} round?")
    assert round_["status"] == "ok", round_
    which = ask(stack, "which objects are round?")
    assert which["status"] == "ok"
    assert which["answer"].startswith(("This is", "These are", "None of the objects"))
    happens = ask(stack, "what happens if I push object 1 left?")
    assert happens["status"] == "ok" and "it will most likely" in happens["answer"]
    can = ask(stack, "what can I do to make it move forward?")  # "it": object 1
    assert can["status"] == "ok"
    assert can["answer"].startswith(("To make object 1", "No single", "Nothing I can do"))


def test_commands_and_a_mixed_sentence(stack):
    table(stack, ("box-cube", -0.30, 0.0))
    push = ask(stack, "push object 1 left")
    assert push["status"] == "ok" and push["answer"].startswith("I did push-left on object 1")
    grasp = ask(stack, "grasp it")
    assert grasp["status"] == "ok" and "-grasp on object 1" in grasp["answer"]
    table(stack, ("box-cube", -0.30, 0.0))
    mixed = ask(stack, "what is object 1 then pull it")
    assert [c["kind"] for c in mixed["clauses"]] == ["what_is", "act"]
    assert mixed["status"] == "ok" and "I did pull on object 1" in mixed["answer"]
    table(stack, ("box-cube", -0.30, 0.0))
    move = ask(stack, "move object 1 left then forward")
    assert move["status"] == "ok" and move["answer"].startswith("I ")
    assert "object 1 left" in move["answer"]


def test_graded_references_and_an_effect_command(stack):
    table(stack, ("cylinder-can", -0.30, -0.10), ("box-cube", -0.30, 0.10))
    tallest = ask(stack, "which is the tallest?")
    assert tallest["status"] in ("ok", "ambiguous"), tallest  # a near tie is asked back
    if tallest["status"] == "ok":
        assert " is the tallest (tall " in tallest["answer"], tallest
        assert [c["kind"] for c in tallest["clauses"]] == ["which_most"]
    knock = ask(stack, "knock over object 1")
    assert knock["status"] == "ok", knock
    assert knock["answer"].startswith(("I did", "Nothing I can do makes object 1")), knock
    assert knock["clauses"][0]["kind"] == "effect"


def test_unknown_words_ambiguity_and_bad_references(stack):
    unknown = ask(stack, "push the purple box")
    assert unknown["status"] == "unknown_words" and unknown["unknown"] == ["purple"]
    assert "cylinder" in unknown["answer"]  # the known words are listed
    assert ask(stack, "box the push")["status"] == "not_understood"
    table(stack, ("box-cube", -0.30, -0.10), ("box-cube", -0.30, 0.10))  # two alike
    nouns = [
        ask(stack, f"what is object {k}")["clauses"][0]["answer"].split("(")[1].split()[0]
        for k in (1, 2)
    ]
    which = ask(stack, f"push the {nouns[0]} left")
    if nouns[0] == nouns[1]:  # the robot calls both the same: it must ask which
        assert which["status"] == "ambiguous", which
        assert "object 1" in which["answer"] and "object 2" in which["answer"]
    else:  # the small preset's models told the two apart (by place): the one it named
        assert which["status"] == "ok" and "on object 1" in which["answer"], (nouns, which)
    direction = ask(stack, "push object 2")
    assert direction["status"] == "ambiguous" and "left, right or forward" in direction["answer"]
    missing = ask(stack, "what is object 7")
    assert missing["status"] == "refused" and "no object 7" in missing["answer"]
    with pytest.raises(RpcError) as info:
        call(stack, LANG, {"op": "ask", "text": 42})
    assert info.value.field == "text"


def test_novel_objects_are_seen_classified_and_acted_on(stack):
    """The die (a box smaller than any the models saw) and pybullet's duck mesh are seen,
    classified by every word model and acted on once per behavior; the report's section
    shows the predictions against what happened."""
    from afford.experiment import novel
    from afford.report import words as report_words

    with pytest.raises(ValueError, match="no novel object"):
        novel.classify_novel(stack, "icub", only={"box-teapot"})
    objects = novel.classify_novel(stack, "icub", only={"box-die", "mesh-duck"})
    assert [e.name for e in objects] == ["box-die", "mesh-duck"]  # the duck is seen
    assert [e.truth.noun for e in objects] == ["box", ""]
    for entry in objects:
        # the thesis's three, the naming candidate on both, and A48 + manner (adverbs learned)
        assert set(entry.targets["noun"]) == {"A48-NL", "A8-NL", "SNL", "AS-NL", "A48M-NL"}
        assert list(entry.affordances) == list(BEHAVIORS)
        for check in entry.affordances.values():
            assert check.predicted in EFFECTS and check.observed in EFFECTS
            assert 0.0 < check.probability <= 1.0
    majority = novel.majority_effects(Client(stack))
    assert set(majority) == set(BEHAVIORS) and set(majority.values()) <= set(EFFECTS)
    summary = novel.affordance_summary(objects, majority)
    right = sum(a.predicted == a.observed for e in objects for a in e.affordances.values())
    assert summary["total"] == 12 and summary["right"] == right
    assert 0 <= summary["majority"] <= 12
    doc = json.loads(msgspec.json.encode({"objects": objects, "affordances": summary}))
    html = "".join(report_words.novel_affordances(doc))  # the report reads novel.json
    assert f"{right} of 12" in html and "Predicted affordances of novel objects" in html


def test_the_odd_one_out_op_and_question(stack):
    """Two cubes and a ball: the op names one object (or none) with every object's score
    and standouts, the question gives the same answer in words, and bad requests are
    refused by name."""
    ids = table(stack, ("box-cube", -0.28, -0.15), ("ball-orange", -0.40, 0.0),
                ("box-cube", -0.28, 0.15))  # fmt: skip
    reply = call(stack, LANG, {"op": "odd_one_out"}, timeout=300)
    assert sorted(o["id"] for o in reply["objects"]) == ids
    assert reply["odd"] in [*ids, -1]
    assert reply["naming"]["noun"] == reply["naming"]["adjective"] == "auto"  # the default
    # the models the learner chose by objects never seen, one per target
    assert set(reply["naming"]) == {"noun", "adjective", "used:noun", "used:edgy-round",
                                    "used:short-tall", "used:thin-thick"}  # fmt: skip
    for entry in reply["objects"]:
        weights = {"noun": 2.0, "adjective": 1.0, "affordance": 0.5}
        assert entry["score"] == sum(weights[s["kind"]] for s in entry["standouts"])
        assert all(s["value"] != s["others"] for s in entry["standouts"])
    if reply["odd"] != -1:
        assert reply["answer"].startswith(f"Object {reply['odd']} (")
        assert " is the odd one out: the others are " in reply["answer"]
    said = ask(stack, "Which one is the odd one out?")
    assert said["status"] == "ok" and said["clauses"][0]["kind"] == "odd_one_out"
    assert said["answer"] == reply["answer"]  # the same table, the same look
    assert (
        call(stack, LANG, {"op": "odd_one_out", "objects": ids}, timeout=300)["odd"] == reply["odd"]
    )
    with pytest.raises(RpcError) as info:
        call(stack, LANG, {"op": "odd_one_out", "objects": [ids[0], 999]}, timeout=300)
    assert info.value.code == "not_found" and info.value.field == "objects"
    assert "999" in info.value.message
    with pytest.raises(RpcError) as info:
        call(stack, LANG, {"op": "odd_one_out", "objects": ids[:2]}, timeout=300)
    assert info.value.code == "conflict" and "3 objects or more" in info.value.message
    with pytest.raises(RpcError) as info:
        call(stack, LANG, {"op": "odd_one_out", "objects": "all"}, timeout=30)
    assert info.value.field == "objects"


def test_relative_adjectives_over_the_stack(stack):
    """The concept service learned taller / thicker / rounder from pairs of the preset's
    objects (the simulator's catalogue for the truth); the compare op and the question."""
    ids = table(stack, ("cylinder-can", -0.30, -0.12), ("box-cube", -0.30, 0.12))
    said = ask(stack, f"is object {ids[0]} taller than object {ids[1]}?")
    assert said["status"] == "ok" and said["clauses"][0]["kind"] == "compare", said
    assert said["answer"].startswith(
        (f"Yes: object {ids[0]} is taller than object {ids[1]} (",
         f"No: object {ids[0]} is shorter than object {ids[1]} (")
    ), said  # fmt: skip
    assert said["clauses"][0]["meaning"]["other"] == f"object {ids[1]}"
    n = len(LAYOUT)
    request = {"op": "compare", "a": [0.1] * n, "b": [0.2] * n, "adjective": "thin"}
    reply = call(stack, "icub/concept/rpc", request)
    assert set(reply["probability"]) == {"AS", "P"}
    assert all(0.0 <= p <= 1.0 for p in reply["probability"].values())
    for request, field in (({"adjective": "heavy"}, "adjective"), ({"a": [0.0] * 3}, "a")):
        body = {"op": "compare", "a": [0.0] * n, "b": [0.0] * n, "adjective": "tall", **request}
        with pytest.raises(RpcError) as info:
            call(stack, "icub/concept/rpc", body)
        assert info.value.field == field, info.value


def test_adverbs_over_the_stack(stack):
    """The concept service learned how the preset's pushes and pulls moved things (the
    stored pose series, the simulator's catalogue for the sizes): the op, the question,
    and what it refuses."""
    (oid,) = table(stack, ("ball-large", -0.30, 0.05))
    n = len(LAYOUT)
    features = [0.3] * n
    reply = call(stack, "icub/concept/rpc", {"op": "adverbs", "features": features,
                                             "behavior": "push-left"})  # fmt: skip
    assert reply["behavior"] == "push-left" and reply["words"], reply
    for pair, guesses in reply["words"].items():
        assert set(guesses) == {"A48", "S"}
        for guess in guesses.values():
            assert guess["label"] in pair.split("-") and 0.0 <= guess["confidence"] <= 1.0
    said = ask(stack, f"how will object {oid} move if i push it left?")
    assert said["status"] == "ok" and said["clauses"][0]["kind"] == "how_moves", said
    assert said["answer"].startswith(f"If I push object {oid} left, it will most likely "), said
    spoken = said["answer"].split("(")[-1]  # the last brackets: each adverb's confidence
    assert all(any(w in spoken for w in pair.split("-")) for pair in reply["words"]), said
    said = ask(stack, "how would it move if you grasped it")
    assert said["status"] == "refused" and "grasps lift them" in said["answer"], said
    nan = {"features": [float("nan")] * n}  # refused by the codec, before any field
    for body, field in (({"behavior": "top-grasp"}, "behavior"), ({"features": [0.0]}, "features"),
                        (nan, None)):  # fmt: skip
        with pytest.raises(RpcError) as info:
            call(stack, "icub/concept/rpc",
                 {"op": "adverbs", "features": features, "behavior": "pull", **body})  # fmt: skip
        assert info.value.code == "bad_request", info.value
        assert field is None or info.value.field == field, info.value
    many = call(stack, "icub/affordance/rpc", {"op": "predict_many",
                                               "features": [features, features]})  # fmt: skip
    one = call(stack, "icub/affordance/rpc", {"op": "predict", "features": features})
    assert many["a48"] == [one["a48"], one["a48"]] and many["a8"][1] == one["a8"]
    with pytest.raises(RpcError) as info:
        call(stack, "icub/affordance/rpc", {"op": "predict_many", "features": [features, [0.0]]})
    assert info.value.field == "features" and "features[1]" in info.value.message


# --- tool pushes (thesis 5.1) ---------------------------------------------------------------


def test_a_push_with_a_held_tool_over_the_bus(stack):
    """The simulator's tool push moves the box and stands the pole back; the language
    service does "push ... with ..."; bad tools are refused naming the field."""
    box, pole = table(stack, ("box-cube", -0.30, 0.05), ("cylinder-pole", -0.20, 0.36))
    reply = call(stack, SIM, {"op": "tool_act", "behavior": "tool-push-left", "object": box,
                              "tool": pole}, timeout=120)  # fmt: skip
    assert reply["effect"] == "moved-left" and reply["behavior"] == "tool-push-left"
    assert reply["after"]["pos"][1] < reply["before"]["pos"][1] - 0.08 and reply["touched"]
    objects = {o["id"]: o for o in call(stack, SIM, {"op": "objects"})["objects"]}
    assert objects[pole]["pose"]["pos"][:2] == pytest.approx([-0.20, 0.36], abs=0.005)
    for tool, code, field in ((box, "bad_request", "tool"), (99, "not_found", "tool")):
        with pytest.raises(RpcError) as bad:
            call(stack, SIM, {"op": "tool_act", "behavior": "tool-push-left", "object": box,
                              "tool": tool})  # fmt: skip
        assert (bad.value.code, bad.value.field) == (code, field)
    spawned = call(stack, SIM, {"op": "spawn", "name": "ball-tennis", "x": -0.4, "y": -0.2})
    ball = spawned["object"]["id"]
    with pytest.raises(RpcError, match="not a tool") as bad:
        call(stack, SIM, {"op": "tool_act", "behavior": "tool-push-left", "object": box,
                          "tool": ball})  # fmt: skip
    assert bad.value.field == "tool"
    box, pole = table(stack, ("box-cube", -0.30, 0.05), ("cylinder-pole", -0.20, 0.36))
    reply = ask(stack, f"push object {box} left with object {pole}")
    assert reply["status"] == "ok", reply
    assert reply["answer"] == f"I pushed object {box} left with object {pole}: it moved left."
    assert reply["clauses"][0]["meaning"]["tool"] == f"object {pole}"
    refused = ask(stack, f"pull object {box} with object {pole}")
    assert refused["status"] == "refused" and "no hook" in refused["answer"]


def test_the_tool_predictor_and_the_planner_with_a_tool(stack):
    """predict_tools answers from the tool run's predictor (and refuses bad rows); the
    planner offered a tool plans with the tool pushes beside the six behaviors."""
    n = len(LAYOUT)
    reply = call(stack, "icub/affordance/rpc",
                 {"op": "predict_tools", "features": [0.1] * n, "tool": [0.2] * n})  # fmt: skip
    assert reply["model"].startswith("tools-") and set(reply["behaviors"]) == set(TOOL_BEHAVIORS)
    for row in reply["behaviors"].values():
        assert len(row) == len(EFFECTS) and sum(row) == pytest.approx(1.0)
    for request, field in (
        ({"features": [0.1] * n, "tool": [0.2] * (n - 1)}, "tool"),
        ({"features": [float("nan")] * n, "tool": [0.2] * n}, "features"),
    ):
        with pytest.raises(RpcError) as bad:
            call(stack, "icub/affordance/rpc", {"op": "predict_tools", **request})
        assert bad.value.code == "bad_request" and bad.value.field.startswith(field)
    ball, pole = table(stack, ("ball-small", -0.58, -0.05), ("cylinder-pole", -0.20, 0.36))
    goal = {"kind": "effect", "effect": "moved-left"}
    plan = call(stack, PLAN, {"op": "plan", "object": ball, "tool": pole, "goal": goal},
                timeout=120)  # fmt: skip
    assert plan["found"] or plan["reason"]
    assert all(s["behavior"] in BEHAVIORS + TOOL_BEHAVIORS for s in plan["steps"])
    for tool, code in ((ball, "bad_request"), (99, "not_found")):
        with pytest.raises(RpcError) as bad:
            call(stack, PLAN, {"op": "plan", "object": ball, "tool": tool, "goal": goal})
        assert (bad.value.code, bad.value.field) == (code, "tool")


# --- names that stay put --------------------------------------------------------------------


def test_each_number_names_its_own_object_after_a_push_knocks_two_together(stack):
    """The regression of the stable-names issue: 10 cm apart, "push object 4 right"
    knocks the cup (3) against the box (2) and perception sees the two as one blob; before
    the one-to-one mapping both were described by that blob. Now neither is (it covers
    both), and each keeps the words of its own earlier views."""
    ids = table(stack, ("cylinder-peg", -0.30, -0.15), ("box-cube-small", -0.30, -0.05),
                ("cup-mug-small", -0.30, 0.05), ("ball-small", -0.30, 0.15))  # fmt: skip

    def words(reply):
        return {o["id"]: (o["noun"], o["adjectives"], o["stale"]) for o in reply["objects"]}

    before = ask(stack, "what is object 1?")
    assert before["status"] == "ok" and len(before["objects"]) == 4, before
    assert all(o["views"] == 1 and not o["stale"] for o in before["objects"]), before
    pushed = ask(stack, f"push object {ids[3]} right")
    assert pushed["status"] == "ok", pushed
    after = ask(stack, "what is object 1?")
    was, now = words(before), words(after)
    seen = {o["id"]: o for o in after["objects"]}
    assert seen[ids[0]]["views"] == 2  # the peg, unmoved and alone: a second view fused
    # (the peg's words, a mean over two views of this preset's 8-instance models, may
    # change: how often they do with the thesis-size models, benchmarks/bench_names.py)
    for k in ids[1:3]:  # the box did not move, the cup was knocked 3 cm against it
        assert now[k][:2] == was[k][:2], (k, was[k], now[k])
    for k in ids[1:3]:  # the box and the cup: one blob, given to neither
        assert seen[k]["stale"] and seen[k]["views"] == 1, seen[k]
    cup = ask(stack, f"what is object {ids[2]}?")
    assert "cannot see it clearly now" in cup["answer"], cup


def test_classify_fuses_views_as_the_mean_of_each_view(stack):
    ids = table(stack, ("box-cube", -0.30, -0.08), ("cylinder-can", -0.30, 0.08))
    snap = call(stack, "icub/perception/rpc", {"op": "snapshot", "frames": 1}, timeout=60)
    views = [o["features"] for o in snap["objects"] if o["presence"] > 0]
    assert len(views) == len(ids)
    one = [call(stack, "icub/concept/rpc", {"op": "classify", "features": v}) for v in views]
    both = call(stack, "icub/concept/rpc", {"op": "classify", "views": views})
    assert both["views"] == 2 and one[0]["views"] == 1
    assert set(both["naming"]) <= {"noun", "edgy-round", "short-tall", "thin-thick"}
    for target, by_model in both["targets"].items():
        for name, guess in by_model.items():
            for label, p in guess["probabilities"].items():
                mean = np.mean([o["targets"][target][name]["probabilities"][label] for o in one])
                assert p == pytest.approx(mean, abs=1e-9), (target, name, label)
    for bad in ({"op": "classify"}, {"op": "classify", "features": views[0], "views": views},
                {"op": "classify", "views": [views[0][:5]]}):  # fmt: skip
        with pytest.raises(RpcError) as exc:
            call(stack, "icub/concept/rpc", bad)
        assert exc.value.code == "bad_request" and exc.value.field, exc.value
