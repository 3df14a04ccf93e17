"""The contract's codecs on small real data: arrays, request decoding, keys, headers."""

from __future__ import annotations

import math

import msgpack
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bus_schema import keys
from bus_schema.arrays import DTYPES, NDArray, decode_array, encode_array
from bus_schema.codec import Codec, find_nonfinite
from bus_schema.errors import BadRequest, Error, RequestError, RpcError
from bus_schema.header import SeqTracker
from bus_schema.registry import all_ports, get
from bus_schema.rpc import Help, Ping, Request, describe_op


class Move(Request, tag="move"):
    """Move an object: metres, robot base frame."""

    target: list[float]
    speed: float = 0.1


CODEC = Codec(Move | Ping | Help)


@pytest.mark.parametrize("name", sorted(DTYPES))
def test_arrays_round_trip_every_dtype(name):
    array = (np.arange(24) % 2 == 0) if name == "bool" else np.arange(24).astype(DTYPES[name])
    array = array.reshape(2, 3, 4)
    wire = encode_array(array)
    assert wire.dtype == name and wire.shape == [2, 3, 4]
    back = decode_array(msgpack_round_trip(wire), "a")
    assert back.dtype == DTYPES[name] and np.array_equal(back, array)


def msgpack_round_trip(wire: NDArray) -> NDArray:
    raw = msgpack.unpackb(
        msgpack.packb({"dtype": wire.dtype, "shape": wire.shape, "data": wire.data})
    )
    return NDArray(**raw)


def test_big_endian_input_is_sent_little_endian():
    array = np.arange(6, dtype=">u2").reshape(2, 3)
    assert np.array_equal(decode_array(encode_array(array)), array)


@pytest.mark.parametrize(
    ("value", "kwargs", "field"),
    [
        (NDArray(dtype="float128", shape=[1], data=b"\0" * 16), {}, "depth.dtype"),
        (NDArray(dtype="uint16", shape=[2, 2], data=b"\0" * 6), {}, "depth.data"),
        (NDArray(dtype="uint16", shape=[-1, 2], data=b""), {}, "depth.shape"),
        (NDArray(dtype="uint16", shape=[1 << 20, 1 << 20], data=b""), {}, "depth.shape"),
        (encode_array(np.zeros((4, 4), np.uint16)), {"shape": (480, 640)}, "depth.shape"),
        (encode_array(np.zeros((4, 4), np.float32)), {"dtype": "uint16"}, "depth.dtype"),
        (encode_array(np.array([0.0, np.inf])), {"finite": True}, "depth.data"),
    ],
)
def test_bad_arrays_name_the_field(value, kwargs, field):
    with pytest.raises(BadRequest) as info:
        decode_array(value, "depth", **kwargs)
    assert info.value.field == field


def test_shape_with_free_dimension():
    points = encode_array(np.zeros((7, 3), np.float32))
    assert decode_array(points, "points", shape=(None, 3)).shape == (7, 3)


@pytest.mark.parametrize(
    ("request_map", "field"),
    [
        ({"op": "move", "target": [0.1, "x"]}, "target[1]"),
        ({"op": "move"}, "target"),
        ({"op": "move", "target": [0.0], "speed": math.nan}, "speed"),
        ({"op": "move", "target": [0.0, math.inf]}, "target[1]"),
        ({"op": "fly"}, "op"),
        ({"op": "move", "target": [], "sped": 1}, "sped"),
        ([1], "payload"),
    ],
)
def test_decode_names_the_bad_field(request_map, field):
    with pytest.raises(BadRequest) as info:
        CODEC.decode(msgpack.packb(request_map))
    assert info.value.field == field
    assert info.value.code == "bad_request"


def test_decode_good_request_and_defaults():
    move = CODEC.decode(msgpack.packb({"op": "move", "target": [0.1, 0.2, 0.3]}))
    assert move == Move(target=[0.1, 0.2, 0.3], speed=0.1)


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=64))
def test_random_bytes_only_ever_raise_bad_request(data):
    try:
        CODEC.decode(data)
    except BadRequest as exc:
        assert exc.field
        assert exc.to_error().code == "bad_request"


def test_find_nonfinite_walks_nested_values():
    assert find_nonfinite({"a": [1.0, {"b": math.nan}]})[0] == "a[1].b"
    assert find_nonfinite(Move(target=[1.0, 2.0])) is None


def test_request_error_rejects_unknown_codes():
    with pytest.raises(ValueError):
        RequestError("x", code="whatever")
    error = RequestError("gone", field="object_id", code="not_found").to_error()
    assert error == Error(code="not_found", field="object_id", message="gone")


def test_help_describes_fields_and_reply():
    doc = describe_op(Move, Ping)
    assert doc.op == "move" and doc.reply == "Ping"
    assert [(f.name, f.required) for f in doc.fields] == [("target", True), ("speed", False)]
    assert doc.fields[1].default == "0.1"


def test_keys_follow_the_yarp_like_convention():
    assert keys.sim_rpc() == "icub/sim/rpc"
    assert keys.sim_rpc(instance="w2") == "icub/sim/w2/rpc"
    assert keys.sim_rpc(instance="main") == "icub/sim/rpc"
    assert keys.kinect_depth(robot="r2", instance="w3") == "r2/kinect/w3/depth"
    assert keys.alive("simulator") == "icub/alive/simulator/main"
    assert keys.parse_alive("icub/alive/simulator/w2") == ("icub", "simulator", "w2")
    assert keys.alive_all(service="kinect") == "icub/alive/kinect/*"
    with pytest.raises(ValueError):
        keys.sim_rpc(instance="w/2")
    with pytest.raises(ValueError):
        keys.alive("sim*")


def test_every_registered_rpc_port_answers_help_ping_and_stats():
    ports = all_ports()
    assert {"alive", "router.rpc"} <= {p.name for p in ports}
    router = get("router.rpc")
    assert {"help", "ping", "stats", "info"} == set(router.op_names())


def test_seq_tracker_counts_gaps_per_source():
    tracker = SeqTracker()
    for seq in (0, 1, 2, 5, 6):
        tracker.update("kinect/main", seq)
    tracker.update("kinect/w2", 10)  # a new source starts anywhere
    assert tracker.update("kinect/w2", 12) == 1
    assert tracker.update("kinect/main", 0) == 0  # the publisher restarted
    assert (tracker.received, tracker.lost) == (8, 3)


def test_rpc_error_carries_code_field_and_message():
    exc = RpcError(Error(code="not_ready", field="model", message="nothing learned yet"), "k/rpc")
    assert (exc.code, exc.field, exc.message) == ("not_ready", "model", "nothing learned yet")
    assert str(exc) == "not_ready [model] from k/rpc: nothing learned yet"


def test_the_contract_carries_the_valid_values_and_help_prints_them():
    from functools import reduce
    from operator import or_

    from bus_schema import planner

    fields = {f.name: f for f in describe_op(planner.Execute, planner.ExecuteReply).fields}
    assert fields["max_depth"].type == "int in [1, 5]"
    assert fields["min_probability"].type == "float in (0, 1]"
    assert fields["distance"].type == "'d_mm' | 'd_pm' | 'd_e'"
    assert fields["goal.kind"].type == "'position' | 'offset' | 'effect'"
    assert fields["goal[kind=position].tolerance"].type == "float in [0.005, 0.2]"
    assert "'grasped'" in fields["goal[kind=effect].effect"].type
    codec = Codec(reduce(or_, planner.PLANNER_RPC.ops))
    for request, field, words in (
        ({"op": "plan", "goal": {"kind": "teleport"}}, "goal.kind", "'position', 'offset'"),
        ({"op": "plan", "goal": {"kind": "effect", "effect": "fly"}}, "goal.effect", "'pulled'"),
        ({"op": "plan", "goal": {"kind": "offset"}, "distance": "d"}, "distance", "'d_pm'"),
        ({"op": "plan", "goal": {"kind": "offset", "tolerance": 1}}, "goal.tolerance", "<= 0.2"),
        ({"op": "execute", "goal": {"kind": "offset"}, "pause": -1}, "pause", ">= 0"),
    ):
        with pytest.raises(BadRequest) as info:
            codec.decode(msgpack.packb(request))
        assert info.value.field == field and words in info.value.message, info.value.message
    goal = codec.decode(msgpack.packb({"op": "plan", "goal": {"kind": "offset", "dy": 0.2}})).goal
    assert isinstance(goal, planner.OffsetGoal) and goal.dy == 0.2 and goal.tolerance == 0.04


def test_the_contracts_shapes_are_the_simulators():
    from bus_schema import sim as contract
    from sim import objects

    assert contract.SHAPES == objects.SHAPES
