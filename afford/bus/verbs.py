"""The YARP tools over Zenoh: name list, ping, wait, read, write, rpc, ports.

Each function takes an open session (or none, for ``ports``), prints to stdout and
returns the process exit code.
"""

from __future__ import annotations

import json
import math
import statistics
import sys
import threading
import time
from typing import Any

import msgspec
import numpy as np
import zenoh

from bus_schema import keys, registry
from bus_schema.arrays import DTYPES, is_array_map
from bus_schema.codec import encode
from bus_schema.errors import RpcError
from bus_schema.header import SeqTracker
from bus_schema.rpc import Help, HelpReply, Ping, Pong
from services.common.bus import alive_instances, close_session, open_session
from services.common.client import Client, call, get_latched


def to_json(value: Any, envelope: bool = False) -> str:
    """One-line JSON of a decoded message; arrays become dtype/shape/min/max summaries."""
    return json.dumps(_summarise(value, envelope), separators=(", ", ": "), allow_nan=True)


def _summarise(value: Any, envelope: bool) -> Any:
    if is_array_map(value):
        return _array_summary(value)
    if isinstance(value, dict):
        return {
            str(k): _summarise(v, envelope) for k, v in value.items() if envelope or k != "header"
        }
    if isinstance(value, list):
        return [_summarise(v, envelope) for v in value]
    if isinstance(value, (bytes, bytearray)):
        return f"<{len(value)} bytes>"
    return value


def _array_summary(value: dict) -> dict:
    out = {"dtype": value["dtype"], "shape": value["shape"]}
    dtype = DTYPES.get(value["dtype"])
    if dtype is None or math.prod(value["shape"]) * dtype.itemsize != len(value["data"]):
        out["invalid"] = True
        return out
    array = np.frombuffer(value["data"], dtype=dtype)
    if array.size:
        out["min"] = array.min().item()
        out["max"] = array.max().item()
    return out


def parse_json(text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise SystemExit(f"afford: not valid JSON ({exc}): {text}") from None


def cmd_list(session: zenoh.Session, robot: str, as_json: bool = False) -> int:
    """Like ``yarp name list``: every live service instance, from liveliness tokens."""
    found = alive_instances(session, robot)
    if as_json:
        rows = [{"service": s, "instance": i, "token": keys.alive(s, i, robot)} for s, i in found]
        print(json.dumps(rows))
        return 0 if found else 1
    if not found:
        print("no live services (is the stack up? `afford up`)")
        return 1
    print(f"{'service':<14} {'instance':<10} token")
    for service, instance in found:
        print(f"{service:<14} {instance:<10} {keys.alive(service, instance, robot)}")
    return 0


def _service_instance(target: str) -> tuple[str, str | None]:
    service, _, instance = target.partition("/")
    return service, instance or None


def cmd_wait(session: zenoh.Session, robot: str, target: str, timeout: float) -> int:
    """Wait until ``service`` (or ``service/instance``) has a liveliness token."""
    service, instance = _service_instance(target)
    key = keys.alive(service, instance, robot) if instance else keys.alive_all(robot, service)
    deadline = time.monotonic() + timeout
    while True:
        for reply in session.liveliness().get(key, timeout=min(1.0, timeout)):
            if reply.ok is not None:
                print(f"{reply.ok.key_expr} is alive")
                return 0
        if time.monotonic() >= deadline:
            print(f"{target}: no liveliness token {key} within {timeout:g} s", file=sys.stderr)
            return 1
        time.sleep(0.1)


def cmd_ping(
    session: zenoh.Session, robot: str, target: str, count: int, rate: bool, timeout: float
) -> int:
    """Round trips to a service's RPC port (``ping`` op); ``rate`` pings flat out for 3 s."""
    service, instance = _service_instance(target)
    key = keys.rpc(service, robot, instance)
    request = Ping()
    times: list[float] = []
    deadline = time.monotonic() + 3.0
    n = 0
    while (rate and time.monotonic() < deadline) or (not rate and n < count):
        started = time.perf_counter()
        try:
            reply = call(session, key, request, Pong, timeout=timeout)
        except RpcError as exc:
            print(f"ping {key}: {exc}", file=sys.stderr)
            return 1
        times.append(1e3 * (time.perf_counter() - started))
        n += 1
        if not rate:
            who = f"{reply.service}/{reply.instance}"
            print(f"{key}: reply from {who} time={times[-1]:.2f} ms")
            if n < count:
                time.sleep(0.2)
    times.sort()
    p99 = times[min(len(times) - 1, int(0.99 * len(times)))]
    summary = f"{len(times)} pings: p50 {statistics.median(times):.2f} ms, p99 {p99:.2f} ms"
    if rate:
        summary += f", {len(times) / 3.0:.0f} round trips/s"
    print(summary)
    return 0


def cmd_rpc(session: zenoh.Session, key: str, text: str, timeout: float) -> int:
    """Send one request (JSON, or ``help``), print the reply; exit 1 on an Error reply."""
    request = Help() if text.strip() == "help" else parse_json(text)
    wants_help = isinstance(request, Help) or request == {"op": "help"}
    try:
        if wants_help:
            print(format_help(call(session, key, Help(), HelpReply, timeout=timeout)))
            return 0
        reply = call(session, key, request, timeout=timeout)  # any op: printed as it came
    except RpcError as exc:
        print(json.dumps({"error": msgspec.to_builtins(exc.error)}))
        return 1
    print(to_json(reply, envelope=True))
    return 0


def cmd_get(session: zenoh.Session, key: str, timeout: float) -> int:
    """Print what the queryable on ``key`` serves (intrinsics, a transform, a scene)."""
    value = get_latched(session, key, Any, timeout)
    if value is not None:
        print(to_json(value, envelope=True))
        return 0
    print(f"nothing is served on {key} (within {timeout:g} s)", file=sys.stderr)
    return 1


def format_help(reply: HelpReply) -> str:
    lines = [f"{reply.key} ({reply.service}):"]
    for op in reply.ops:
        fields = ", ".join(
            f"{f.name}: {f.type}" + ("" if f.required else f" = {f.default}") for f in op.fields
        )
        lines.append(f"  {op.op}({fields}) -> {op.reply}")
        if op.doc:
            lines.append(f"      {op.doc}")
    return "\n".join(lines)


def cmd_write(
    session: zenoh.Session,
    key: str,
    text: str,
    source: str,
    rate: float = 0.0,
    count: int = 0,
) -> int:
    """Publish a JSON message (reliable, BLOCK) with a header if it has none: once, or at
    ``rate`` Hz (``count`` messages, 0: until Ctrl-C), the header's seq counting up."""
    message = parse_json(text)
    if rate < 0 or count < 0:
        print("afford write: --rate and --count must be >= 0", file=sys.stderr)
        return 2
    stamped = isinstance(message, dict) and "header" not in message
    publisher = session.declare_publisher(key, congestion_control=zenoh.CongestionControl.BLOCK)
    total = count if count else (0 if rate else 1)
    sent = 0
    started = time.monotonic()
    try:
        while total == 0 or sent < total:
            if stamped:
                header = {
                    "schema": "cli.write",
                    "version": 1,
                    "seq": sent,
                    "stamp": time.time(),
                    "source": source,
                    "sim_time": -1.0,
                }
                message = {**message, "header": header}
            publisher.put(encode(message))
            sent += 1
            if rate:  # on a fixed schedule: a late message does not delay the next ones
                delay = started + sent / rate - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
    except KeyboardInterrupt:
        print()
    finally:
        publisher.undeclare()
    print(f"published {sent} message{'s' * (sent != 1)} on {key}")
    return 0


def field_of(value: Any, path: str) -> Any:
    """``value``'s field at a dotted ``path`` (``objects.0.box``, ``header.seq``); raises
    KeyError naming the part that is not there."""
    for part in path.split(".") if path else []:
        if isinstance(value, dict) and part in value:
            value = value[part]
        elif (
            isinstance(value, list)
            and part.lstrip("-").isdigit()
            and -len(value) <= int(part) < len(value)
        ):
            value = value[int(part)]
        else:
            have = (
                sorted(map(str, value))
                if isinstance(value, dict)
                else f"{len(value)} items"
                if isinstance(value, list)
                else type(value).__name__
            )
            raise KeyError(f"no {part!r} in {path!r} (there: {have})")
    return value


def cmd_read(
    session: zenoh.Session,
    key: str,
    envelope: bool,
    count: int | None,
    field: str = "",
) -> int:
    """Print each message on ``key`` as one-line JSON until Ctrl-C (or ``count`` messages);
    ``field``: only that field of each (a dotted path).

    Drops are counted from header sequence numbers per publisher and reported at the end.
    """
    tracker = SeqTracker()
    done = threading.Event()
    lock = threading.Lock()
    printed = [0]
    bad_field: list[str] = []

    def on_sample(sample: zenoh.Sample) -> None:
        try:
            value = msgspec.msgpack.decode(sample.payload.to_bytes())
        except msgspec.DecodeError as exc:
            line = json.dumps({"key": str(sample.key_expr), "undecodable": str(exc)})
        else:
            header = value.get("header") if isinstance(value, dict) else None
            gap = 0
            if isinstance(header, dict) and "seq" in header:
                with lock:
                    gap = tracker.update(str(header.get("source")), int(header["seq"]))
            if field:
                try:
                    value = field_of(value, field)
                except KeyError as exc:
                    with lock:
                        bad_field.append(f"{sample.key_expr}: {exc.args[0]}")
                    done.set()
                    return
            line = to_json(value, envelope or bool(field))
            if envelope:
                line = json.dumps({"key": str(sample.key_expr), "lost_before": gap}) + " " + line
        with lock:
            if done.is_set():
                return
            print(line, flush=True)
            printed[0] += 1
            if count is not None and printed[0] >= count:
                done.set()

    sub = session.declare_subscriber(key, on_sample)
    try:
        while not done.wait(0.2):
            continue
    except KeyboardInterrupt:
        print()
    finally:
        sub.undeclare()
    if bad_field:
        print(f"afford read: {bad_field[0]}", file=sys.stderr)
        return 2
    print(f"# {printed[0]} messages, {tracker.lost} lost", file=sys.stderr)
    return 0


def cmd_ports(robot: str, as_json: bool = False) -> int:
    """Every registered port with its kind, key and message types, from bus_schema."""
    ports = sorted(registry.all_ports(), key=lambda p: p.template)
    if as_json:
        rows = [
            {
                "key": p.template.replace("{robot}", robot),
                "kind": p.kind,
                "service": p.service,
                "types": p.type_names(),
                "doc": p.doc,
            }
            for p in ports
        ]
        print(json.dumps(rows))
        return 0
    for port in ports:
        template = port.template.replace("{robot}", robot)
        print(f"{template:<40} {port.kind:<10} {port.service:<12} {port.type_names()}")
        print(f"{'':<40} {port.doc}")
    return 0


def cmd_ask(session: zenoh.Session, robot: str, text: str, timeout: float) -> int:
    """Print the language service's answer to ``text``; exit 0 when it was understood."""
    try:
        reply = Client(session, robot).language.ask(text=text, timeout=max(timeout, 600.0))
    except RpcError as exc:
        print(f"afford ask: {exc}", file=sys.stderr)
        return 1
    print(reply.answer)
    return 0 if reply.status in ("ok", "ambiguous") else 2


def cmd_console(session: zenoh.Session, robot: str, as_json: bool, timeout: float) -> int:
    """Print the console's URL (``--json``: its info); exit 1 when no console answers."""
    try:
        info = Client(session, robot).console.info(timeout=timeout)
    except RpcError as exc:
        print(f"afford console: no console answers ({exc.message}); `afford up` starts one, "
              "or `python -m services.console`", file=sys.stderr)  # fmt: skip
        return 1
    if as_json:
        print(json.dumps(msgspec.to_builtins(info)))
    else:
        print(info.url)
    return 0


def console_url(router: str, robot: str, timeout: float = 5.0) -> str | None:
    """The running console's URL, or None (no console, no router)."""
    try:
        session = open_session(router, shm=False)  # a command's session: see base_config
    except zenoh.ZError:
        return None
    try:
        return Client(session, robot).console.info(timeout=timeout).url
    except RpcError:
        return None
    finally:
        close_session(session, 2.0)
