"""Past the thesis (its 5.1) over the whole real stack, on a small preset the real workers
collect once for the module (``tests/integration/learned.py``): objects the models never
saw, relative adjectives, adverbs, pushes with a held tool and plans that offer one."""

from __future__ import annotations

import pytest

from bus_schema.errors import RpcError
from bus_schema.sim import BEHAVIORS, EFFECTS, TOOL_BEHAVIORS
from core.features import LAYOUT
from services.common.client import Client, call
from tests.integration.learned import PLAN, SIM, ask, learned_stack, table

# The module's stack takes a few minutes to build, in the first test's setup.
pytestmark = pytest.mark.timeout(900)


@pytest.fixture(scope="module")
def stack(module_router, module_bus, tmp_path_factory):
    with learned_stack(module_router, module_bus, tmp_path_factory.mktemp("beyond")) as bus:
        yield bus


# --- objects never seen ---------------------------------------------------------------------


def test_novel_objects_are_seen_classified_and_acted_on(stack, tmp_path):
    """The die (a box smaller than any the models saw) and pybullet's duck mesh are seen,
    classified by every word model and acted on once per behavior; the report's section
    shows the predictions against what happened."""
    from afford.experiment import novel
    from afford.report import inputs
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
    assert summary.total == 12 and summary.right == right
    assert 0 <= summary.majority <= 12
    path = tmp_path / "novel.json"  # written and read back as the main job and report do
    inputs.write(path, inputs.NovelFile(objects=objects, affordances=summary))
    html = "".join(report_words.novel_affordances(inputs.read(path, inputs.NovelFile)))
    assert f"{right} of 12" in html and "Predicted affordances of novel objects" in html


# --- relative adjectives and adverbs (thesis 5.1) ---------------------------------------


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
    assert said["clauses"][0]["meaning"]["other"]["number"] == ids[1]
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
    assert reply["clauses"][0]["meaning"]["tool"]["number"] == pole
    refused = ask(stack, f"pull object {box} with object {pole}")
    assert refused["status"] == "refused" and "no hook" in refused["answer"]


def test_a_pull_with_a_held_hook_over_the_bus(stack):
    """The hook pulls a cube at the table's far end toward the body and lies back where it
    was; a straight tool's pull and the hook's push are refused naming the tool; the
    language pulls "with the hook" (what perception's box shows as one, no learned noun)."""
    cube, hook, pole = table(stack, ("box-cube", -0.56, 0.05), ("hook-long", -0.20, -0.32),
                             ("cylinder-pole", -0.20, 0.36))  # fmt: skip
    reply = call(stack, SIM, {"op": "tool_act", "behavior": "tool-pull", "object": cube,
                              "tool": hook}, timeout=120)  # fmt: skip
    assert reply["effect"] == "pulled" and reply["touched"]
    assert reply["after"]["pos"][0] > reply["before"]["pos"][0] + 0.08  # toward the body
    objects = {o["id"]: o for o in call(stack, SIM, {"op": "objects"})["objects"]}
    assert objects[hook]["pose"]["pos"][:2] == pytest.approx([-0.20, -0.32], abs=0.005)
    for tool, behavior, words in ((pole, "tool-pull", "no hook"),
                                  (hook, "tool-push-left", "does not push")):  # fmt: skip
        with pytest.raises(RpcError, match=words) as bad:
            call(stack, SIM, {"op": "tool_act", "behavior": behavior, "object": cube,
                              "tool": tool}, timeout=60)  # fmt: skip
        assert (bad.value.code, bad.value.field) == ("bad_request", "tool")
    cube, hook = table(stack, ("box-cube", -0.56, 0.05), ("hook-long", -0.20, -0.32))
    reply = ask(stack, f"pull object {cube} with the hook")
    assert reply["status"] == "ok", reply
    assert reply["answer"].startswith(f"I pulled object {cube} with object {hook}: ")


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


def test_the_planner_chooses_what_to_hold(stack):
    """With ``choose_tool`` the planner weighs the hand alone and every object on the table
    perception sees as one a hand could push with (the pole, not the cube), and keeps the
    best plan by its own ranking; naming a tool as well is refused. ``info(tools)`` is the
    tool predictor's, its features indexing the tool row's layout."""
    from core import tool_relations

    ball, pole, cube = table(stack, ("ball-small", -0.58, -0.05), ("cylinder-pole", -0.20, 0.36),
                             ("box-cube", -0.30, -0.25))  # fmt: skip
    goal = {"kind": "offset", "dx": 0.0, "dy": -0.15}
    plan = call(stack, PLAN, {"op": "plan", "object": ball, "choose_tool": True, "goal": goal},
                timeout=300)  # fmt: skip
    options = {o["tool"]: o for o in plan["options"]}
    assert set(options) == {0, pole} and cube not in options, plan["options"]
    kept = options[plan["tool"]]
    assert (kept["found"], kept["steps"]) == (plan["found"], len(plan["steps"]))
    if plan["found"]:
        assert all(len(plan["steps"]) <= o["steps"] for o in options.values() if o["found"])
    if plan["tool"] == 0:  # the hand alone holds nothing to push with
        assert not {s["behavior"] for s in plan["steps"]} & set(TOOL_BEHAVIORS)
    with pytest.raises(RpcError) as bad:
        call(stack, PLAN, {"op": "plan", "object": ball, "tool": pole, "choose_tool": True,
                           "goal": goal})  # fmt: skip
    assert (bad.value.code, bad.value.field) == ("bad_request", "choose_tool")
    info = call(stack, "icub/affordance/rpc", {"op": "info", "tools": True})
    assert info["model"].startswith("tools-") and set(info["behaviors"]) <= set(TOOL_BEHAVIORS)
    assert all(0 <= k < tool_relations.WIDTH for b in info["behaviors"].values()
               for k in b["selected"])  # fmt: skip
