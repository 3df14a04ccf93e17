"""The affordance service over the real bus, on a store of real interaction records."""

from __future__ import annotations

import numpy as np
import pytest

from bus_schema.errors import RpcError
from core.experience import Truth
from core.features import LAYOUT
from services.affordance.store import ExperienceStore, Interaction
from services.common.client import call

AFF = "icub/affordance/rpc"
HEIGHT = LAYOUT.index("dim_z")


def fill(path, n_objects: int = 30):
    """Pushes knock tall objects over and slide short ones; grasps lift thin ones only.
    Three features vary (height, width and one of noise); the rest are constant."""
    store = ExperienceStore(path)
    store.start_run("r", LAYOUT)
    rng = np.random.default_rng(0)
    for i in range(n_objects):
        before = np.zeros(len(LAYOUT))
        before[0] = rng.normal()
        before[HEIGHT] = rng.uniform(0.03, 0.22)
        before[LAYOUT.index("dim_x")] = rng.uniform(0.03, 0.2)
        before[-1] = 1.0
        for behavior in ("push-left", "top-grasp"):
            if behavior == "push-left":
                label = "knocked" if before[HEIGHT] > 0.12 else "moved-left"
            else:
                label = "grasped" if before[LAYOUT.index("dim_x")] < 0.08 else "no-change"
            store.record(
                Interaction(
                    "r", f"obj{i}", 0, behavior, i, label, before, before * 0, {}, np.zeros((2, 8))
                )
            )
    store.close()


@pytest.fixture
def affordance(start_service, tmp_path):
    return start_service("services.affordance", "affordance", AFFORD_DATA_DIR=tmp_path)


def test_no_model_yet_then_train_evaluate_predict(bus, affordance, tmp_path):
    with pytest.raises(RpcError) as info:
        call(bus, AFF, {"op": "predict", "features": [0.0] * len(LAYOUT)})
    assert info.value.code == "not_ready"
    with pytest.raises(RpcError) as info:
        call(bus, AFF, {"op": "train"})
    assert info.value.code == "not_ready"  # no store yet
    fill(tmp_path / "experience.sqlite")
    trained = call(bus, AFF, {"op": "train"}, timeout=120)
    assert trained["samples"] == {"push-left": 30, "top-grasp": 30}
    assert (tmp_path / "models" / trained["model"]).exists()
    table = call(bus, AFF, {"op": "evaluate", "folds": 5}, timeout=120)["behaviors"]
    assert table["push-left"]["avg"] >= 90 and len(table["push-left"]["folds"]) == 5
    assert table["top-grasp"]["avg"] >= 90
    # the ablation on the box pose and size alone: the height and width decide here too
    ablation = call(bus, AFF, {"op": "evaluate", "selection": "geometry"}, timeout=120)
    assert ablation["behaviors"]["push-left"]["avg"] >= 90
    assert list((tmp_path / "models").glob("evaluation-geometry-*-seed0.json"))
    tall = np.zeros(len(LAYOUT))
    tall[HEIGHT], tall[LAYOUT.index("dim_x")], tall[-1] = 0.2, 0.05, 1.0
    reply = call(bus, AFF, {"op": "predict", "features": tall.tolist()})
    effects = reply["effects"]
    push = reply["behaviors"]["push-left"]
    assert effects[int(np.argmax(push))] == "knocked"
    assert len(reply["a48"]) == 2 * 8 and len(reply["a8"]) == 8
    assert call(bus, AFF, {"op": "info"})["data_hash"] == trained["data_hash"]
    for request, field in (
        ({"op": "predict", "features": [0.0, 1.0]}, "features"),
        ({"op": "predict", "features": [float("nan")] * len(LAYOUT)}, "features[0]"),
        ({"op": "train", "run": "nope"}, "run"),
        ({"op": "evaluate", "folds": 1}, "folds"),
        ({"op": "train", "selection": "magic"}, "selection"),
    ):
        with pytest.raises(RpcError) as info:
            call(bus, AFF, request, timeout=60)
        assert info.value.field == field, request


@pytest.mark.parametrize("service", ["affordance", "concept"])
@pytest.mark.parametrize("bad", ["corrupt", "foreign"])
def test_a_bad_saved_model_is_refused_by_name_and_the_service_serves(
    bus, start_service, tmp_path, service, bad
):
    """A truncated pickle, or one holding something else, beside its record: the service
    starts, says which file it skipped and why, and trains or learns anew."""
    import json
    import pickle

    models = tmp_path / "models"
    models.mkdir()
    whole = pickle.dumps({"a": list(range(100))})
    payload = whole[: len(whole) // 2] if bad == "corrupt" else pickle.dumps(["not", "a model"])
    (models / f"{service}-bad.pkl").write_bytes(payload)
    (models / f"{service}-bad.json").write_text(json.dumps({"file": f"{service}-bad.pkl"}))
    start_service(f"services.{service}", service, AFFORD_DATA_DIR=tmp_path)
    key = f"icub/{service}/rpc"
    request = {"op": "predict", "features": [0.0] * len(LAYOUT)}
    if service == "concept":
        request = {"op": "categories"}
    with pytest.raises(RpcError) as info:
        call(bus, key, request)
    assert info.value.code == "not_ready"
    assert (
        f"{service}-bad.pkl" in info.value.message and "could not be loaded" in info.value.message
    )
    assert ("holds a list" in info.value.message) == (bad == "foreign")
    if service == "affordance":  # and it still trains
        fill(tmp_path / "experience.sqlite")
        assert call(bus, key, {"op": "train"}, timeout=120)["samples"]


def test_the_store_is_served_over_the_bus(bus, affordance, tmp_path):
    """The experience store behind the affordance port: a run declared, interactions
    recorded once whatever the retries, listed, and read back in chunks; bad records refused
    by field with nothing stored."""
    from bus_schema.affordance import InteractionRecord
    from bus_schema.arrays import encode_array
    from services.common.client import Client
    from services.common.experience import iter_run

    store = Client(bus).affordance
    with pytest.raises(RpcError) as info:  # an empty store: say what to do
        store.interactions()
    assert info.value.code == "not_ready" and "afford collect" in info.value.message
    info_reply = store.begin_run(run="bus", layout=LAYOUT, config={"seed": 3})
    assert info_reply.count == 0 and info_reply.features == len(LAYOUT)
    assert store.begin_run(run="bus", layout=LAYOUT).config == {"seed": 3}  # a second call

    def record(i: int, behavior: str = "push-left", size: int = len(LAYOUT)):
        before = np.full(size, float(i))
        return InteractionRecord(
            object=f"obj{i}", placement=0, behavior=behavior, seed=i, label="moved-left",
            before=before.tolist(), after=(before + 1).tolist(), truth=Truth(noun="box"),
            samples=encode_array(np.arange(16, dtype=float).reshape(2, 8)),
        )  # fmt: skip

    for i in range(7):
        assert store.record(run="bus", interaction=record(i)).stored
    again = store.record(run="bus", interaction=record(3))  # a retried record: no duplicate
    assert not again.stored and again.count == 7
    assert sorted(store.keys(run="bus").keys) == [(f"obj{i}", 0, "push-left", i) for i in range(7)]
    (run,) = store.runs().runs
    assert run.run == "bus" and run.count == 7
    name, layout, items = iter_run(store, chunk=3, samples=True)  # 3 chunks
    items = list(items)
    assert (
        name == "bus"
        and layout == LAYOUT
        and [i.object for i in items] == [f"obj{i}" for i in range(7)]
    )
    assert items[2].after[0] == 3.0 and items[2].effect[5] == 1.0
    assert items[0].samples.shape == (2, 8) and items[0].truth == Truth(noun="box")
    assert list(iter_run(store)[2])[0].samples.shape == (0, 8)  # no series unless asked
    for call_, field, code in (
        (lambda: store.record(run="nope", interaction=record(9)), "run", "not_found"),
        (
            lambda: store.record(run="bus", interaction=record(9, size=5)),
            "interaction",
            "bad_request",
        ),
        (
            lambda: store.record(run="bus", interaction=record(9, "kick")),
            "interaction.behavior",
            "bad_request",
        ),
        (lambda: store.begin_run(run="bus", layout=["x"]), "layout", "conflict"),
        (lambda: store.begin_run(run="../etc", layout=LAYOUT), "run", "bad_request"),
        (lambda: store.interactions(limit=0), "limit", "bad_request"),
        (lambda: store.interactions(run="nope"), "run", "not_found"),
    ):
        with pytest.raises(RpcError) as info:
            call_()
        assert (info.value.field, info.value.code) == (field, code), info.value
    assert store.runs().runs[0].count == 7  # nothing stored by the refused ones


def test_a_tool_run_is_learned_from_its_relations_and_held_out_by_tool(bus, affordance, tmp_path):
    """Tool pushes whose effect only a relation decides (the tool's reach past the object's
    centre line, ``core.tool_relations``): the relations and the object's box alone predict
    it; folds grouped by tool, the balanced accuracy beside; ``predict_tools`` reads the same
    relations; ``by_tool`` on a run without tools is refused by name."""
    from core import tool_relations as tr

    store = ExperienceStore(tmp_path / "experience.sqlite")
    store.start_run("r-tools", tr.layout()[: 2 * len(LAYOUT)])
    rng = np.random.default_rng(1)
    lengths = {f"stick{k}": 0.08 + 0.03 * k for k in range(6)}  # 8-23 cm
    box = [LAYOUT.index(n) for n in ("pos_x", "pos_y", "pos_z", "dim_x", "dim_y", "dim_z")]
    for i in range(72):
        name = f"stick{i % 6}"
        obj, tool = np.zeros(len(LAYOUT)), np.zeros(len(LAYOUT))
        side = rng.uniform(0.04, 0.10)
        obj[box] = [-0.30, 0.05, -0.02, side, side, 0.06]
        tool[box] = [-0.20, 0.36, 0.10, 0.024, 0.024, lengths[name]]
        obj[-1] = tool[-1] = 1.0
        obj[:20] = tool[:20] = rng.uniform(size=20)  # a histogram of noise
        past = tr.relations(obj, tool, "tool-push-left")[tr.RELATIONS.index("rel.tip_past_centre")]
        label = "moved-left" if past > tr.CENTRE_PAST else "no-change"
        store.record(Interaction("r-tools", f"obj{i}", 0, "tool-push-left", i, label,
                                 np.concatenate([obj, tool]), np.zeros(2 * len(LAYOUT)),
                                 Truth(tool=name), np.zeros((2, 8))))  # fmt: skip
    store.close()
    trained = call(bus, AFF, {"op": "train", "run": "r-tools"}, timeout=120)
    assert trained["model"].startswith("tools-") and trained["samples"] == {"tool-push-left": 72}
    geometry = call(bus, AFF, {"op": "evaluate", "run": "r-tools", "selection": "geometry"},
                    timeout=120)["behaviors"]["tool-push-left"]  # fmt: skip
    assert geometry["avg"] >= 90 and geometry["balanced"] >= 90
    by_tool = call(bus, AFF, {"op": "evaluate", "run": "r-tools", "by_tool": True}, timeout=120)
    assert len(by_tool["behaviors"]["tool-push-left"]["folds"]) == 5
    kept = call(bus, AFF, {"op": "evaluations", "kind": "tools", "by_tool": True})
    assert [e["by_tool"] for e in kept["evaluations"]] == [True]
    long_pole = np.zeros(len(LAYOUT))
    long_pole[box], long_pole[-1] = [-0.20, 0.36, 0.10, 0.024, 0.024, 0.30], 1.0
    near = np.zeros(len(LAYOUT))
    near[box], near[-1] = [-0.30, 0.05, -0.02, 0.05, 0.05, 0.06], 1.0
    reply = call(bus, AFF, {"op": "predict_tools", "features": near.tolist(),
                            "tool": long_pole.tolist()})  # fmt: skip
    left = reply["behaviors"]["tool-push-left"]
    assert reply["effects"][int(np.argmax(left))] == "moved-left"
    fill(tmp_path / "experience.sqlite")  # a run of the hand's behaviors beside it
    for request in ({"run": "r", "by_tool": True},
                    {"run": "r-tools", "by_tool": True, "by_object": True}):  # fmt: skip
        with pytest.raises(RpcError) as info:
            call(bus, AFF, {"op": "evaluate", **request}, timeout=60)
        assert (info.value.code, info.value.field) == ("bad_request", "by_tool")
