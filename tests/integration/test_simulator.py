"""The simulator service over the real bus: behaviors, tutor labels, ports, bad requests."""

from __future__ import annotations

import threading
import time

import msgpack
import numpy as np
import pytest

from bus_schema.errors import RpcError
from services.common.client import call

SIM = "icub/sim/rpc"


@pytest.fixture
def sim(start_service, engine):  # every test of the simulator's ports, on each engine
    return start_service("services.simulator", "simulator", timeout=60, AFFORD_ENGINE=engine)


def wait_for(condition, timeout: float) -> bool:
    """Poll ``condition`` until it holds (True) or ``timeout`` s pass (False)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.02)
    return bool(condition())


def spawn_and_act(bus, key, behavior, x, y, name="", **custom):
    call(bus, key, {"op": "reset", "seed": 0})
    request = {"op": "spawn", "x": x, "y": y, **({"name": name} if name else {"body": custom})}
    oid = call(bus, key, request)["object"]["id"]
    call(bus, key, {"op": "settle", "max_time": 1.0})
    return call(bus, key, {"op": "act", "behavior": behavior, "object": oid}, timeout=60)


def error_of(bus, request: dict) -> dict:
    with pytest.raises(RpcError) as info:
        call(bus, SIM, request)
    return {"code": info.value.code, "field": info.value.field, "message": info.value.error.message}


@pytest.mark.parametrize(
    ("name", "x", "y", "behavior", "effect"),
    [
        ("box-cube", -0.28, 0.10, "push-left", "moved-left"),
        ("box-cube", -0.28, 0.10, "push-right", "moved-right"),
        ("box-cube", -0.28, 0.10, "push-forward", "moved-forward"),
        ("box-cube", -0.28, 0.10, "pull", "pulled"),
        ("box-cube", -0.28, 0.10, "top-grasp", "grasped"),
        ("cylinder-pole", -0.28, 0.10, "push-left", "knocked"),
        ("ball-tennis", -0.28, -0.25, "push-left", "no-change"),
        ("box-wide-flat", -0.28, 0.10, "top-grasp", "no-change"),
        ("box-cube", -0.60, 0.10, "push-left", "no-change"),
    ],
)
def test_each_effect_label_over_the_bus(bus, sim, name, x, y, behavior, effect):
    reply = spawn_and_act(bus, SIM, behavior, x, y, name=name)
    assert reply["effect"] == effect, reply["reason"]
    samples = reply["samples"]
    assert samples["dtype"] == "float64" and samples["shape"][1] == 8
    rows = np.frombuffer(samples["data"], "<f8").reshape(samples["shape"])
    assert rows[0, 0] == 0.0 and reply["duration"] - 1 / 30 <= rows[-1, 0] <= reply["duration"]
    if x < -0.5:
        assert not reply["reached"] and "out of reach" in reply["reason"]
    elif y < -0.2:  # the push would take the ball off the table's edge: not started
        assert not reply["reached"] and "no room on the table" in reply["reason"]
    else:
        assert reply["reached"] and reply["touched"] and reply["touches"]


def test_help_catalogue_placements_objects_state(bus, sim):
    ops = {op["op"] for op in call(bus, SIM, {"op": "help"})["ops"]}
    assert {"reset", "spawn", "remove", "objects", "state", "act", "settle"} <= ops
    catalogue = call(bus, SIM, {"op": "catalogue"})["objects"]
    assert len(catalogue) == 35 and {c["noun"] for c in catalogue} == {
        "box",
        "cylinder",
        "ball",
        "cup",
    }
    extras = call(bus, SIM, {"op": "catalogue", "extras": True})["objects"][35:]
    assert [(c["name"], c["hook"], c["tool"], c["extra"]) for c in extras] == [
        ("hook-long", True, False, True), ("hook-short", True, False, True),
    ]  # fmt: skip
    assert not any(c["extra"] or c["hook"] for c in catalogue)
    assert len(call(bus, SIM, {"op": "placements", "seed": 0})["placements"]) == 413
    flat = call(bus, SIM, {"op": "placements", "seed": 0, "total": 6, "uniform": True})[
        "placements"
    ]
    assert len(flat) == 6 and all(-0.63 <= p["x"] <= -0.10 for p in flat)  # drawn, no margins
    call(bus, SIM, {"op": "reset", "seed": 1})
    cup = call(bus, SIM, {"op": "spawn", "name": "cup-mug", "x": -0.3, "y": 0.0})["object"]
    assert cup["noun"] == "cup" and cup["adjectives"]["edgy-round"] == "round" and cup["on_table"]
    hook = call(bus, SIM, {"op": "spawn", "name": "hook-short", "x": -0.2, "y": 0.3})["object"]
    assert hook["on_table"] and hook["adjectives"]["edgy-round"] == "edgy"
    call(bus, SIM, {"op": "remove", "object": hook["id"]})
    state = call(bus, SIM, {"op": "state"})
    assert [o["id"] for o in state["objects"]] == [cup["id"]]
    assert "r_elbow" in state["joints"] and "torso_pitch" in state["joints"]
    assert call(bus, SIM, {"op": "remove", "object": cup["id"]})["objects"] == []


def test_custom_primitive_over_the_bus(bus, sim, engine, request):
    if engine == "mujoco":  # strict: the day MuJoCo slides it, this fails and is looked at
        request.applymarker(pytest.mark.xfail(strict=True, reason=TIPPING))
    reply = spawn_and_act(
        bus, SIM, "push-right", -0.28, 0.10, shape="box", size=[0.05, 0.05, 0.05], mass=0.1
    )
    assert reply["effect"] == "moved-right"


#: the one disagreement of the simulator's tests between the engines (docs/engines.md)
TIPPING = (
    "a 5 cm cube pushed 1 mm above its centre is at the edge of tipping (pybullet tilts it "
    "6 degrees as it slides); MuJoCo tips it over: knocked"
)


def test_bad_requests_name_the_problem_and_the_service_keeps_serving(bus, sim):
    call(bus, SIM, {"op": "reset"})
    oid = call(bus, SIM, {"op": "spawn", "name": "box-cube", "x": -0.3, "y": 0.1})["object"]["id"]
    cases = [
        ({"op": "act", "behavior": "push-left", "object": 99}, "not_found", "object"),
        ({"op": "act", "behavior": "juggle", "object": oid}, "bad_request", "behavior"),
        ({"op": "act", "behavior": "pull", "object": oid, "hand": "x"}, "bad_request", "hand"),
        ({"op": "spawn", "name": "box-cube", "x": 0.5, "y": 0.0}, "bad_request", "x"),
        ({"op": "spawn", "name": "box-cube", "x": -0.3, "y": float("nan")}, "bad_request", "y"),
        ({"op": "spawn", "name": "teapot", "x": -0.3, "y": 0.0}, "not_found", "name"),
        (
            {
                "op": "spawn",
                "name": "box-cube",
                "body": {"shape": "box", "size": [0.1, 0.1, 0.1]},
                "x": -0.3,
                "y": 0.0,
            },
            "bad_request",
            "name",
        ),
        (
            {"op": "spawn", "body": {"shape": "mesh", "path": "/nope.obj"}, "x": -0.3, "y": 0.0},
            "bad_request",
            "body.path",
        ),
        (
            {"op": "spawn", "body": {"shape": "box", "size": [0.1, 0.1]}, "x": -0.3, "y": 0.0},
            "bad_request",
            "body.size",
        ),
        (
            {"op": "spawn", "body": {"shape": "cone", "radius": 0.1}, "x": -0.3, "y": 0.0},
            "bad_request",
            "body.shape",
        ),
        (
            {"op": "spawn", "body": {"shape": "sphere", "radius": -1}, "x": -0.3, "y": 0.0},
            "bad_request",
            "body.radius",
        ),
        ({"op": "remove", "object": 42}, "not_found", "object"),
        ({"op": "settle", "max_time": -1}, "bad_request", "max_time"),
    ]
    for request, code, field in cases:
        error = error_of(bus, request)
        assert (error["code"], error["field"]) == (code, field), (request, error)
    objects = call(bus, SIM, {"op": "objects"})["objects"]
    assert [o["id"] for o in objects] == [oid]  # nothing lost, still serving


def test_scene_queryable_describes_every_body_and_changes_are_published(bus, sim):
    published = []
    sub = bus.declare_subscriber("icub/sim/scene", lambda s: published.append(s.payload.to_bytes()))
    for _ in range(20):  # reset until its scene arrives: the subscription is routed
        call(bus, SIM, {"op": "reset"})
        if wait_for(lambda: published, 1.0):
            break
    reset_scene = published[-1]
    call(bus, SIM, {"op": "spawn", "name": "cup-mug", "x": -0.3, "y": 0.0})
    assert wait_for(lambda: published[-1] != reset_scene, 10.0)
    sub.undeclare()
    bodies = [len(msgpack.unpackb(p)["bodies"]) for p in (reset_scene, published[-1])]
    assert bodies == [3, 4]
    reply = next(iter(bus.get("icub/sim/scene", timeout=10)))
    scene = msgpack.unpackb(reply.ok.payload.to_bytes())
    kinds = {b["name"]: b["kind"] for b in scene["bodies"]}
    assert kinds["icub_upper_body"] == "robot" and kinds["table"] == "scenery"
    cup = next(b for b in scene["bodies"] if b["name"] == "cup-mug")
    assert len(cup["parts"]) > 10 and cup["pose"]["pos"][0] == pytest.approx(-0.3, abs=0.01)
    assert scene["header"]["schema"] == "sim.Scene"


def test_state_stream_runs_idle_and_through_a_behavior(bus, sim):
    seen = []
    lock = threading.Lock()

    def on_state(sample):
        message = msgpack.unpackb(sample.payload.to_bytes())
        with lock:
            seen.append((message["header"]["seq"], message["header"]["sim_time"]))

    arrivals = []
    sub = bus.declare_subscriber(
        "icub/sim/state", lambda s: (on_state(s), arrivals.append(time.monotonic()))
    )
    try:
        assert wait_for(lambda: len(seen) >= 31, 30.0)  # idle, it keeps publishing
        with lock:
            idle = len(seen)
            rate = (seen[30][0] - seen[0][0]) / (arrivals[30] - arrivals[0])
        assert 5 < rate < 120, rate  # about 30 Hz of wall time: seqs over a measured interval
        reply = spawn_and_act(bus, SIM, "push-left", -0.28, 0.10, name="box-cube")
        end = reply["duration"]
        assert wait_for(lambda: len(seen) - idle >= 0.8 * 30 * end, 10.0)
    finally:
        sub.undeclare()
    with lock:
        during = [t for _, t in seen[idle:]]
        seqs = [s for s, _ in seen]
    assert seqs == sorted(seqs)
    assert len(during) >= 0.8 * 30 * reply["duration"]  # 30 Hz of sim time while acting


def test_same_seed_same_final_pose_and_instances_are_separate_worlds(
    bus, start_service, sim, engine
):
    start_service("services.simulator", "simulator", instance="w2", timeout=60,
                  AFFORD_ENGINE=engine)  # fmt: skip
    finals = [
        spawn_and_act(bus, key, "push-left", -0.3, 0.12, name="cylinder-can")["after"]
        for key in (SIM, "icub/sim/w2/rpc", SIM)
    ]
    assert finals[0] == finals[1] == finals[2]  # bit for bit, in two processes
    call(bus, SIM, {"op": "reset"})
    call(bus, "icub/sim/w2/rpc", {"op": "spawn", "name": "ball-small", "x": -0.3, "y": 0.0})
    assert call(bus, SIM, {"op": "objects"})["objects"] == []
    assert len(call(bus, "icub/sim/w2/rpc", {"op": "objects"})["objects"]) == 2


def test_reach_refuses_a_way_through_an_object_before_anything_moves(bus, sim):
    """The calibration's kind of move: checked first; nothing moves when it would go through
    an object (the hand knocked a ball 24 cm before this check)."""
    call(bus, SIM, {"op": "reset"})
    target = {"hand": "r", "x": -0.30, "y": 0.10, "z": 0.05}  # a calibration pose
    oid = call(bus, SIM, {"op": "spawn", "name": "box-cube", "x": -0.30, "y": 0.10})["object"]["id"]
    call(bus, SIM, {"op": "settle"})
    before_joints = call(bus, SIM, {"op": "state"})["joints"]
    before_pose = call(bus, SIM, {"op": "objects"})["objects"][0]["pose"]
    for check in (False, True):
        with pytest.raises(RpcError) as info:
            call(bus, SIM, {"op": "reach", **target, "check": check})
        assert info.value.code == "conflict", info.value
        assert f"object {oid} (box-cube)" in info.value.message
        assert "nothing was moved" in info.value.message
    assert call(bus, SIM, {"op": "state"})["joints"] == before_joints
    assert call(bus, SIM, {"op": "objects"})["objects"][0]["pose"] == before_pose
    # the way clear: the check moves nothing, the reach gets there
    call(bus, SIM, {"op": "remove", "object": oid})
    assert call(bus, SIM, {"op": "reach", **target, "check": True})["reached"]
    assert call(bus, SIM, {"op": "state"})["joints"] == before_joints
    reply = call(bus, SIM, {"op": "reach", **target})
    assert reply["reached"] and reply["error"] < 0.01, reply


def test_info_names_the_engine_and_every_act_reply_carries_it(bus, sim, engine):
    info = call(bus, SIM, {"op": "info"})
    assert info["engine"] == engine and info["dt"] == pytest.approx(1 / 240)
    assert info["version"] and info["version"] != "unknown"
    assert spawn_and_act(bus, SIM, "pull", -0.28, 0.10, name="box-cube")["engine"] == engine


def test_an_unknown_engine_is_refused_by_name_before_the_bus_opens(router):
    import os
    import subprocess
    import sys
    from pathlib import Path

    env = {**os.environ, **router.env, "AFFORD_ENGINE": "bullet3"}
    out = subprocess.run([sys.executable, "-m", "services.simulator"], env=env,
                         cwd=Path(__file__).resolve().parents[2], capture_output=True,
                         text=True, timeout=60)  # fmt: skip
    assert out.returncode == 2
    assert "engine must be one of ['pybullet', 'mujoco'], got 'bullet3'" in out.stderr
