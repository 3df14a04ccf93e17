"""The whole real stack with a small preset collected, trained and learned, as the
planner, language and beyond-the-thesis tests share it (one per test module: a few minutes
to build, in the first test's setup), and what those tests send it."""

from __future__ import annotations

import os
from contextlib import contextmanager

from bus_schema.errors import RpcError
from core.features import LAYOUT
from services.common.client import call
from tests.conftest import Services
from tests.integration.experiment import collect
from tests.procs import REPO

SIM, PLAN, LANG = "icub/sim/rpc", "icub/planner/rpc", "icub/language/rpc"

#: replies of one state of the stack: (port, op) -> ("ok", "") or (error code, message)
Replies = dict[tuple[str, str], tuple[str, str]]


def every_op(bus, learn: bool = False) -> Replies:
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
            {"op": "evaluations", "by_object": True},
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
            {"op": "results"},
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


@contextmanager
def learned_stack(router, bus, data, states: dict[str, Replies] | None = None):
    """Every service on ``router`` with ``data`` as their folder; the preset collected,
    the predictors trained, the concepts learned, and a tool run collected and trained;
    yields ``bus``. ``states``: filled with ``every_op``'s replies when fresh, once
    collected and once learned (the every-state test's); None skips them."""
    services = Services(router, bus)
    try:
        services.start_stack(data)
        env = dict(os.environ, PYTHONPATH=str(REPO), AFFORD_DATA_DIR=str(data), **router.env)
        if states is not None:
            states["fresh"] = every_op(bus, learn=True)  # an empty data folder
        collect(env, "--run", "p", "--objects", "4", "--placements", "2")
        if states is not None:
            states["collected"] = every_op(bus)  # nothing learned yet
        call(bus, "icub/affordance/rpc", {"op": "train"}, timeout=600)
        call(bus, "icub/concept/rpc", {"op": "learn", "trials": 2, "epochs": 5}, timeout=900)
        # the pushes with a held tool: their own run (p-tools) and predictor, collected after
        # a grasp left the arm up holding a box (before the markers: the collection's
        # calibration must clear the table first)
        (box,) = table(bus, ("box-cube-small", -0.30, 0.10))
        call(bus, SIM, {"op": "act", "behavior": "top-grasp", "object": box}, timeout=120)
        collect(env, "--run", "p", "--tools", "--objects", "4", "--placements", "2")
        call(bus, "icub/affordance/rpc", {"op": "train", "run": "p-tools"}, timeout=600)
        if states is not None:
            states["learned"] = every_op(bus)
        yield bus
    finally:
        failures = services.stop_all()
        assert not failures, "\n".join(failures)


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
