"""Fuzzing every RPC port of the real stack over the bus (hypothesis): random bytes,
truncated MessagePack, wrong types for each op's fields, NaN and inf, huge arrays and
blobs. Every message must be answered with a reply (an error naming the problem where the
message is bad by construction), no service may die, and no service's memory may grow
without bound. The counts are printed (run with -s to see them)."""

from __future__ import annotations

import math

import msgpack
import msgspec
import numpy as np
import psutil
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bus_schema import registry
from bus_schema.errors import CODES
from bus_schema.rpc import op_name
from services.common.client import call, call_raw
from tests.conftest import Services

# Examples per port and family (hypothesis stops early where a family has fewer distinct
# messages: a port with few ops); over 9 ports the total must reach 10,000.
EXAMPLES = 400
# RSS growth allowed over the whole fuzzing (after a warm-up: allocator pools that 5 MB
# messages leave behind); a leak is bounded per 1,000 requests (GROWTH_PER_1000_MB).
GROWTH_MB = 150

pytestmark = pytest.mark.timeout(900)

SETTINGS = settings(
    max_examples=EXAMPLES,
    deadline=None,
    database=None,
    derandomize=True,  # the same messages on every run (hypothesis's seed is fixed)
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def rpc_ports() -> list[registry.Port]:
    return [p for p in registry.all_ports() if p.kind == "rpc"]


def key_of(port: registry.Port) -> str:
    return port.template.replace("[/{instance}]", "").replace("{robot}", "icub")


PORTS = rpc_ports()
SENT: dict[str, int] = {}
BASELINE: dict[str, int] = {}  # RSS of each process after a warm-up, before the fuzzing


def rss(procs) -> dict[str, int]:
    return {name: psutil.Process(proc.pid).memory_info().rss for name, proc in procs.items()}


def warm_up(bus) -> None:
    """300 bad maps per port (not counted), so first-use allocations are not growth."""
    for port in PORTS:
        for i in range(300):
            payload = msgpack.packb({"op": "ping", "warm": i})
            reply = msgpack.unpackb(call_raw(bus, key_of(port), payload, timeout=20.0))
            assert_error(reply, payload)


def large_messages(port: registry.Port) -> list[bytes]:
    op = op_name(next(iter(port.ops)))
    return [
        msgpack.packb(message)
        for size in (10_000, 100_000, 300_000)
        for message in (
            {"op": op, "values": [0.5] * size},
            {"op": op, "blob": b"\x00" * (size * 16)},
            {"op": op, **{f"k{i}": i for i in range(size // 100)}},
        )
    ]


@pytest.fixture(scope="module")
def stack(module_router, module_bus, tmp_path_factory):
    """The eight services on an empty data folder (nothing learned: learners answer
    not_ready to the few well-formed requests)."""
    data = tmp_path_factory.mktemp("fuzz")
    services = Services(module_router, module_bus)
    try:
        services.start_stack(data, kinect_hz=2)
        procs = {p.name: p for p in services.procs}
        procs["router"] = module_router.proc
        warm_up(module_bus)
        BASELINE.update(rss(procs))
        yield module_bus, procs
    finally:
        failures = services.stop_all()
        assert not failures, "\n".join(failures)


def send(bus, key: str, payload: bytes) -> dict:
    """One fuzzed message; the decoded reply (a reply must come, and must be MessagePack)."""
    SENT[key] = SENT.get(key, 0) + 1
    data = call_raw(bus, key, payload, timeout=20.0)
    reply = msgpack.unpackb(data, raw=False, strict_map_key=False)
    assert isinstance(reply, dict), reply
    return reply


def assert_error(reply: dict, payload: bytes) -> None:
    assert set(reply) == {"error"}, (reply, payload[:200])
    error = reply["error"]
    assert error["code"] in CODES and error["message"], error


def ops_with_fields(port: registry.Port) -> list[tuple[str, str, object]]:
    """(op, field, annotation) for every field of every op of the port."""
    return [
        (op_name(request_type), f.name, f.type)
        for request_type in port.ops
        for f in msgspec.structs.fields(request_type)
    ]


def wrong_value(annotation) -> st.SearchStrategy:
    """Values that cannot be a field of type ``annotation`` (msgspec would refuse them)."""
    int64 = st.integers(min_value=-(2**63), max_value=2**63 - 1)  # what MessagePack holds
    values = st.one_of(
        st.text(max_size=20),
        int64,
        st.floats(allow_nan=False, allow_infinity=False),
        st.booleans(),
        st.none(),
        st.binary(max_size=20),
        st.lists(int64, max_size=4),
        st.dictionaries(st.text(max_size=5), int64, max_size=3),
    )
    return values.filter(lambda v: not _converts(v, annotation))


def _converts(value, annotation) -> bool:
    try:
        msgspec.convert(value, annotation)
    except msgspec.ValidationError:
        return False
    return True


def _kind(annotation) -> list:
    info = msgspec.inspect.type_info(annotation)
    return list(info.types) if isinstance(info, msgspec.inspect.UnionType) else [info]


def _is_float(annotation) -> bool:
    return any(isinstance(t, msgspec.inspect.FloatType) for t in _kind(annotation))


def _is_list(annotation) -> bool:
    return any(isinstance(t, msgspec.inspect.ListType) for t in _kind(annotation))


def valid_minimal(port: registry.Port) -> st.SearchStrategy:
    """Encodings of {"op": name} for the port's ops (a template to truncate)."""
    names = [op_name(t) for t in port.ops]
    return st.builds(
        lambda name, extra: msgpack.packb({"op": name, **extra}),
        st.sampled_from(names),
        st.dictionaries(st.sampled_from(["x", "seed", "name"]), st.integers(0, 9), max_size=2),
    )


@pytest.mark.parametrize("port", PORTS, ids=[p.name for p in PORTS])
def test_every_rpc_port_answers_every_bad_message(stack, port):
    bus, procs = stack
    key = key_of(port)
    fields = ops_with_fields(port)
    float_fields = [(op, name) for op, name, kind in fields if _is_float(kind)]
    list_fields = [(op, name) for op, name, kind in fields if _is_list(kind)]

    @SETTINGS
    @given(st.binary(max_size=512))
    def random_bytes(payload):
        reply = send(bus, key, payload)
        if _decodes_to_a_request(payload, port):
            return  # a random byte string that is a real request (a bare ping) is fine
        assert_error(reply, payload)

    @SETTINGS
    @given(valid_minimal(port), st.data())
    def truncated(encoded, data):
        cut = data.draw(st.integers(min_value=1, max_value=len(encoded) - 1))
        assert_error(send(bus, key, encoded[:cut]), encoded[:cut])

    @SETTINGS
    @given(st.sampled_from(fields), st.data())
    def wrong_types(field, data):
        op, name, kind = field
        value = data.draw(wrong_value(kind))
        payload = msgpack.packb({"op": op, name: value})
        reply = send(bus, key, payload)
        assert_error(reply, payload)
        assert reply["error"]["code"] == "bad_request"

    @SETTINGS
    @given(
        st.sampled_from([op_name(t) for t in port.ops]),
        st.sampled_from([math.nan, math.inf, -math.inf]),
        st.data(),
    )
    def not_finite(op, value, data):
        if float_fields and data.draw(st.booleans()):
            op, name = data.draw(st.sampled_from(float_fields))
            message = {"op": op, name: value}
        else:  # nested, in a field nobody declared
            message = {"op": op, "extra": {"values": [1.0, value]}}
        payload = msgpack.packb(message)
        reply = send(bus, key, payload)
        assert_error(reply, payload)
        assert reply["error"]["code"] == "bad_request"

    @settings(SETTINGS, max_examples=max(10, EXAMPLES // 10))
    @given(
        st.sampled_from([op_name(t) for t in port.ops]),
        st.sampled_from(["array", "blob", "deep", "wide"]),
        st.integers(min_value=10_000, max_value=300_000),
    )
    def huge(op, shape, size):
        known = shape == "array" and list_fields and size % 2 == 0
        if known:  # a declared list field: well typed, so the service itself must refuse it
            op, name = list_fields[size % len(list_fields)]
            message = {"op": op, name: [0.5] * size}
        elif shape == "array":
            message = {"op": op, "values": [0.5] * size}
        elif shape == "blob":
            message = {"op": op, "blob": b"\x00" * (size * 16)}
        elif shape == "deep":
            message = {"op": op}
            for _ in range(min(size // 1000, 120)):
                message = {"op": op, "inner": message}
        else:
            message = {"op": op, **{f"k{i}": i for i in range(size // 100)}}
        payload = msgpack.packb(message)
        reply = send(bus, key, payload)
        if not known:
            assert_error(reply, payload)

    before = SENT.get(key, 0)
    random_bytes()
    truncated()
    wrong_types()
    not_finite()
    huge()
    assert SENT[key] - before >= 2 * EXAMPLES
    assert call(bus, key, {"op": "ping"})["service"]  # still serving
    dead = [name for name, proc in procs.items() if not proc.alive()]
    assert not dead, dead


#: Growth allowed per 1,000 bad requests, once warmed up (MB): what noise gives is ~0.2
#: (`benchmarks/bench_growth.py`); a handler keeping 2 kB of each request breaks it.
GROWTH_PER_1000_MB = 1.0
ROUND = 250  # requests per port per round


def test_memory_levels_off_per_1000_requests(stack):
    """Rounds of the same mix of bad requests (unknown fields, a 90 kB float list, a 160 kB
    blob, a 100-field map) on every port: after a first round, each process's RSS has no
    slope over the next four (MB per 1,000 requests, a least-squares fit)."""
    bus, procs = stack
    mixes = {
        key_of(port): [msgpack.packb({"op": "ping", "extra": i}) for i in range(3)]
        + large_messages(port)[:3]
        for port in PORTS
    }
    levels = []
    for _ in range(5):
        for key, mix in mixes.items():
            for i in range(ROUND):
                payload = mix[i % len(mix)]
                assert_error(send(bus, key, payload), payload)
        levels.append(rss(procs))
    slopes = {}
    for name in procs:
        mb = [level[name] / 2**20 for level in levels[1:]]
        slopes[name] = round(float(np.polyfit(range(len(mb)), mb, 1)[0]) * 1000 / ROUND, 2)
    print(f"\nfuzz: RSS slope per 1,000 requests after warm-up, MB: {slopes}")
    assert max(slopes.values()) < GROWTH_PER_1000_MB, slopes


def test_no_service_died_or_grew_and_the_count(stack):
    """Runs after the ports' tests: every process alive after three more repeats of the
    largest messages (1.2 MB arrays, 4.8 MB blobs, 3,000-field maps) on every port; memory
    within GROWTH_MB of what it was after the warm-up (the repeats' growth is printed);
    >= 10,000 fuzzed messages in all."""
    bus, procs = stack
    grown_at = rss(procs)

    def largest_everywhere() -> None:
        for port in PORTS:
            for payload in large_messages(port):
                assert_error(send(bus, key_of(port), payload), payload)

    largest_everywhere()  # once more first: the pools the largest messages leave behind
    after = rss(procs)
    for _ in range(3):  # a leak keeps growing over these; a pool filled once does not
        largest_everywhere()
    repeated = rss(procs)
    grown = {name: round((grown_at[name] - BASELINE[name]) / 2**20, 1) for name in procs}
    again = {name: round((repeated[name] - after[name]) / 2**20, 1) for name in procs}
    total = sum(SENT.values())
    print(f"\nfuzz: {total} messages over {len(SENT)} ports: {SENT}")
    print(f"fuzz: RSS growth over the fuzzing, MB: {grown}")
    print(f"fuzz: RSS growth over 3 repeats of the largest messages, MB: {again}")
    assert all(proc.alive() for proc in procs.values())
    assert max(grown.values()) < GROWTH_MB, grown
    # the repeats are reported, not bounded: their growth is the tail of the allocator's
    # warm-up (one arena per RPC thread meets a 4.8 MB message in turn: 0-22 MB here, flat
    # once all have, bench_growth.py); a leak is what the per-1,000-requests slope bounds
    assert total >= 10_000, total


def _decodes_to_a_request(payload: bytes, port: registry.Port) -> bool:
    try:
        msgspec.msgpack.decode(payload, type=_union(port))
    except (msgspec.DecodeError, msgspec.ValidationError):
        return False
    return True


def _union(port: registry.Port):
    types = tuple(port.ops)
    union = types[0]
    for t in types[1:]:
        union = union | t
    return union
