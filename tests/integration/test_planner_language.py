"""The planner and the language service over the whole real stack, on a small preset the
real workers collect once for the module (``tests/integration/learned.py``): every op in
every state, plans, execution with a re-plan forced by moving the object by hand mid-plan,
every question and command form, unknown words, ambiguity, a sentence mixing a question and
a command, the odd one out, names that stay put, and bad requests."""

from __future__ import annotations

import threading

import msgpack
import numpy as np
import pytest

from bus_schema.errors import RpcError
from core.matching import covers
from services.common.client import call
from services.language.views import TOUCH
from tests.integration.learned import LANG, PLAN, SIM, Replies, ask, learned_stack, table

# The module's stack (8 services, a preset collected, trained and learned) takes a few
# minutes to build, in the first test's setup: more than the suite's 120 s per test.
pytestmark = pytest.mark.timeout(900)

# What every state of the stack answers to a valid request of every op (the every-state
# test below): filled in while the module's stack is built.
STATES: dict[str, Replies] = {}


@pytest.fixture(scope="module")
def stack(module_router, module_bus, tmp_path_factory):
    data = tmp_path_factory.mktemp("pipeline")
    with learned_stack(module_router, module_bus, data, STATES) as bus:
        yield bus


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


def test_describe_capability_cancel_and_greeting_over_the_bus(stack):
    """Issue 43's first kinds on the real stack: answered from the predictions and the
    table; a cancellation and a greeting move nothing."""
    table(stack, ("cylinder-can", -0.30, 0.0))
    before = call(stack, SIM, {"op": "state"})["objects"][0]["pose"]
    about = ask(stack, "tell me about object 1")
    assert about["status"] == "ok" and about["answer"].startswith("Object 1 is"), about
    assert "What I expect each behavior to do to it: top grasp:" in about["answer"]
    able = ask(stack, "which objects can you knock over?")
    assert able["status"] == "ok" and able["clauses"][0]["kind"] == "can_do", able
    assert able["answer"].startswith(("Most likely: object 1", "None of them")), able
    one = ask(stack, "can you push object 1 left?")
    assert one["answer"].startswith(("Yes: if I push object 1 left", "Probably not: if I")), one
    no = ask(stack, "don't push object 1")
    assert (no["status"], no["answer"]) == ("ok", "All right: I will not push object 1.")
    hello = ask(stack, "hello")
    assert hello["status"] == "ok" and hello["answer"].startswith("Hello!"), hello
    after = call(stack, SIM, {"op": "state"})["objects"][0]["pose"]
    assert np.allclose(after["pos"], before["pos"], atol=1e-3), (before, after)


def test_places_and_the_robots_memory_over_the_bus(stack):
    """Issue 43: a reference by place told from where perception sees each object, then
    what the robot did, why, and undoing it, from its own record of the conversation."""
    table(stack, ("box-cube", -0.30, -0.12), ("cylinder-can", -0.30, 0.12))
    left = ask(stack, "what is the left one?")  # the robot's left: object 1
    assert left["status"] == "ok" and left["answer"].startswith("Object 1 is"), left
    mine = ask(stack, "what is the object on my left?")  # the person's left: the robot's right
    assert mine["status"] == "ok" and mine["answer"].startswith("Object 2 is"), mine
    assert mine["clauses"][0]["meaning"]["ref"]["place"] == "right"
    pull = ask(stack, "pull the one on the right")
    assert pull["status"] == "ok" and pull["answer"].startswith("I did pull on object 2"), pull
    did = ask(stack, "what did you do to object 2?")
    assert did["status"] == "ok" and did["answer"].startswith("To object 2 I did pull ("), did
    why = ask(stack, "why did you pull object 2?")
    assert why["answer"] == "To pull object 2: you asked me to, saying 'pull the one on the right'."
    undo = ask(stack, "undo that")
    assert undo["clauses"][0]["kind"] == "undo", undo
    undone = ("I moved object 2 back", "I tried to move object 2 back",
              "Object 2 is where it was", "I cannot undo that")  # fmt: skip
    assert undo["answer"].startswith(undone), undo


def test_a_question_asked_during_a_push_is_answered_after_it(stack):
    (oid,) = table(stack, ("box-cube", -0.30, 0.0))  # one conversation: one ask at a time
    first, moving, out = [], threading.Event(), {}

    def on_state(sample):  # the arm on its way from where it first was: the push under way
        joints = msgpack.unpackb(sample.payload.to_bytes())["joints"]
        first[:] = first or [joints]
        if any(abs(joints[j] - first[0][j]) > 0.02 for j in joints):
            moving.set()

    sub = stack.declare_subscriber("icub/sim/state", on_state)
    pusher = threading.Thread(target=lambda: out.update(push=ask(stack, f"push object {oid} left")))
    try:
        pusher.start()
        assert moving.wait(120), "the arm never moved"
        did = ask(stack, "what did you just do?")
    finally:
        pusher.join(600)
        sub.undeclare()
    assert out["push"]["status"] == "ok", out
    assert did["answer"].startswith("Last, I did push-left"), did
    assert f"on object {oid}, when you said 'push object {oid} left'" in did["answer"], did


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
    table(stack, ("box-cube", -0.30, 0.0))  # an object 1 (the test runs alone too)
    unknown = ask(stack, "push the purple box")
    assert unknown["status"] == "unknown_words" and unknown["unknown"] == ["purple"]
    assert "cylinder" in unknown["answer"]  # the known words are listed
    near = unknown["nearest"]["purple"]  # and the nearest of them named back
    assert near and all(w in unknown["answer"] for w in near), unknown
    typo = ask(stack, "what is objcet 1")  # a misspelling read as the known word, said so
    assert typo["status"] == "ok" and typo["corrected"] == {"objcet": "object"}, typo
    assert typo["answer"].startswith("(I read 'objcet' as 'object'.)"), typo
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
    empty = ask(stack, "")  # bad input (issue 43's bound): a clear answer, the service on
    assert empty["status"] == "not_understood" and "say something" in empty["answer"], empty
    long = ask(stack, "push the box left " * 278)  # 5,004 characters
    assert long["status"] == "not_understood" and "60 words" in long["answer"], long
    binary = ask(stack, bytes(range(256)).decode("latin-1"))  # control bytes and accents
    assert binary["status"] in ("unknown_words", "not_understood") and binary["answer"], binary
    with pytest.raises(RpcError) as info:
        call(stack, LANG, {"op": "ask", "text": b"\x00\xff"})  # bytes, not a string
    assert info.value.field == "text"
    assert ask(stack, "what is object 1")["status"] == "ok"  # still serving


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


# --- names that stay put --------------------------------------------------------------------


def test_each_number_names_its_own_object_after_a_push_knocks_two_together(stack):
    """The regression of the stable-names issue: 10 cm apart, "push object 4 right"
    knocks the cup (3) against the box (2). Perception may cut the two apart (issue 43:
    where it sees free space behind a link between them) or not (a mug pressed flat to a
    cube shows its crease in some frames only); whichever it does, no number is named from
    a box that also covers another object's place: each is seen alone or keeps its words."""
    ids = table(stack, ("cylinder-peg", -0.30, -0.15), ("box-cube-small", -0.30, -0.05),
                ("cup-mug-small", -0.30, 0.05), ("ball-small", -0.30, 0.15))  # fmt: skip
    before = ask(stack, "what is object 1?")
    assert before["status"] == "ok" and len(before["objects"]) == 4, before
    assert all(o["views"] == 1 and not o["stale"] for o in before["objects"]), before
    was = {o["id"]: (o["noun"], o["adjectives"]) for o in before["objects"]}
    pushed = ask(stack, f"push object {ids[3]} right")
    assert pushed["status"] == "ok", pushed
    after = ask(stack, "what is object 1?")
    seen = {o["id"]: o for o in after["objects"]}
    assert seen[ids[0]]["views"] == 2  # the peg, unmoved and alone: a second view fused
    named = {o["id"]: o for o in call(stack, LANG, {"op": "table"}, timeout=60)["objects"]}
    at = {o["id"]: o["pose"]["pos"][:2] for o in call(stack, SIM, {"op": "objects"})["objects"]}
    assert np.linalg.norm(np.subtract(at[ids[1]], at[ids[2]])) < 0.08  # knocked together
    for k in ids[1:3]:
        o = named[k]
        if o["stale"]:  # not seen alone: the words of its own earlier view
            assert (o["noun"], o["adjectives"]) == was[k] and o["views"] == 1, o
        else:  # seen alone: its box holds no other object's place
            others = [p for j, p in at.items() if j != k]
            assert not any(covers(o["box"], p, TOUCH) for p in others), (k, o["box"], at)
    answer = ask(stack, f"what is object {ids[2]}?")
    assert answer["status"] == "ok" and f"Object {ids[2]} is" in answer["answer"], answer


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
