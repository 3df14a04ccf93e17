"""The RPC contract over the real bus: a real router, a real service process, real queries."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import time

import msgpack
import numpy as np
import pytest

from bus_schema.arrays import encode_array
from bus_schema.errors import RpcError
from services.common.client import call, call_raw
from tests.procs import REPO

ECHO = "icub/echo/rpc"


@pytest.fixture
def echo(start_service):
    return start_service("tests.echo_service", "echo")


def error_of(session, payload: bytes) -> dict:
    reply = msgpack.unpackb(call_raw(session, ECHO, payload))
    assert set(reply) == {"error"}, reply
    return reply["error"]


def test_msgpack_only_client_makes_an_rpc(router, echo):
    """A peer with zenoh and msgpack but no msgspec talks to the port."""
    script = textwrap.dedent(
        f"""
        import sys
        sys.modules["msgspec"] = None  # importing msgspec now fails
        import msgpack, zenoh
        conf = zenoh.Config()
        conf.insert_json5("mode", '"client"')
        conf.insert_json5("connect/endpoints", '["{router.endpoint}"]')
        conf.insert_json5("scouting/multicast/enabled", "false")
        with zenoh.open(conf) as session:
            req = msgpack.packb({{"op": "echo", "text": "hi", "values": [1.5, 2.5],
                                  "array": {{"dtype": "uint16", "shape": [2, 3],
                                            "data": bytes(range(12))}}}})
            reply = next(iter(session.get("{ECHO}", payload=req, timeout=10)))
            print(msgpack.unpackb(reply.ok.payload.to_bytes()))
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", script], cwd=REPO, capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 0, out.stderr
    reply = eval(out.stdout.strip())  # a printed dict of plain values
    expected_sum = float(np.frombuffer(bytes(range(12)), "<u2").sum())
    assert reply == {"text": "hi", "total": 4.0, "shape": [2, 3], "array_sum": expected_sum}


@pytest.mark.parametrize(
    ("payload", "field", "words"),
    [
        (b"\xc1\x00\xff", "payload", "MessagePack"),
        (msgpack.packb({"op": "echo", "text": 5}), "text", "str"),
        (msgpack.packb({"op": "echo"}), "text", "missing"),
        (
            msgpack.packb({"op": "echo", "text": "x", "values": [1.0, float("nan")]}),
            "values[1]",
            "finite",
        ),
        (msgpack.packb({"op": "echo", "text": "x", "typo": 1}), "typo", "unknown"),
        (msgpack.packb({"op": "nope"}), "op", "unknown op"),
        (msgpack.packb({"text": "x"}), "op", "missing"),
        (msgpack.packb([1, 2, 3]), "payload", "map"),
        (b"", "payload", "empty"),
    ],
)
def test_bad_input_gets_an_error_naming_the_field(bus, echo, payload, field, words):
    error = error_of(bus, payload)
    assert error["code"] == "bad_request"
    assert error["field"] == field
    assert words.lower() in error["message"].lower()
    # ...and the service answers the next good request
    assert call(bus, ECHO, {"op": "echo", "text": "still here"})["text"] == "still here"


def test_bad_arrays_are_named(bus, echo):
    good = encode_array(np.zeros((2, 2), np.float32))
    short = {"dtype": "float32", "shape": [3, 3], "data": good.data}
    assert (
        error_of(bus, msgpack.packb({"op": "echo", "text": "", "array": short}))["field"]
        == "array.data"
    )
    odd = {"dtype": "complex64", "shape": [1], "data": b"\0" * 8}
    assert (
        error_of(bus, msgpack.packb({"op": "echo", "text": "", "array": odd}))["field"]
        == "array.dtype"
    )
    nan = encode_array(np.array([1.0, np.nan]))
    request = {
        "op": "echo",
        "text": "",
        "array": {"dtype": nan.dtype, "shape": nan.shape, "data": nan.data},
    }
    assert error_of(bus, msgpack.packb(request))["field"] == "array.data"


def test_domain_exceptions_map_to_codes_and_bugs_to_internal(bus, echo):
    for kind, code in (("unreachable", "unreachable"), ("slip", "conflict"), ("bug", "internal")):
        with pytest.raises(RpcError) as info:
            call(bus, ECHO, {"op": "fail", "kind": kind})
        assert info.value.code == code
    assert call(bus, ECHO, {"op": "ping"})["service"] == "echo"


def test_help_lists_ops_and_request_fields(bus, echo):
    reply = call(bus, ECHO, {"op": "help"})
    ops = {op["op"]: op for op in reply["ops"]}
    assert set(ops) == {"echo", "rendezvous", "fail", "help", "ping", "stats"}
    fields = {f["name"]: f for f in ops["echo"]["fields"]}
    assert fields["text"]["required"] and fields["text"]["type"] == "str"
    assert not fields["values"]["required"]
    assert ops["echo"]["reply"] == "EchoReply"


def test_thousand_concurrent_queries_are_all_answered(bus, echo):
    handlers = [
        bus.get(ECHO, payload=msgpack.packb({"op": "echo", "text": str(i)}), timeout=30)
        for i in range(1000)
    ]
    texts = []
    for handler in handlers:
        for reply in handler:
            texts.append(msgpack.unpackb(reply.ok.payload.to_bytes())["text"])
    assert sorted(texts, key=int) == [str(i) for i in range(1000)]


def test_slow_handlers_are_served_concurrently(bus, echo):
    """Four requests meet inside the handler at once: each returns only if all four got in."""
    handlers = [
        bus.get(
            ECHO, payload=msgpack.packb({"op": "rendezvous", "n": 4, "timeout": 10.0}), timeout=20
        )
        for _ in range(4)
    ]
    met = [msgpack.unpackb(r.ok.payload.to_bytes())["met"] for h in handlers for r in h]
    assert met == [True] * 4


def test_no_service_on_the_key_is_an_unavailable_error(bus):
    with pytest.raises(RpcError) as info:
        call(bus, "icub/nobody/rpc", {"op": "ping"}, timeout=1.0)
    assert info.value.code == "unavailable"


def test_sigterm_exits_zero_within_five_seconds(router, start_service, bus):
    proc = start_service("tests.echo_service", "echo", instance="w2", AFFORD_TICK_HZ=50)
    assert call(bus, "icub/echo/w2/rpc", {"op": "ping"})["instance"] == "w2"
    started = time.monotonic()
    code = proc.terminate(timeout=10.0)
    elapsed = time.monotonic() - started
    assert code == 0, proc.report()
    assert elapsed < 5.0, f"took {elapsed:.1f} s to stop"
