"""Calling RPC ports: one request map out, one reply map back, Error replies raised."""

from __future__ import annotations

from typing import Any, TypeVar

import msgspec
import zenoh

from bus_schema.codec import encode
from bus_schema.errors import Error, RpcError

T = TypeVar("T")


def call_raw(session: zenoh.Session, key: str, payload: bytes, timeout: float = 10.0) -> bytes:
    """Send ``payload`` as a query on ``key``; return the first reply's bytes.

    Raises RpcError ``unavailable`` when nothing answers within ``timeout`` seconds.
    """
    for reply in session.get(key, payload=payload, timeout=timeout):
        if reply.ok is not None:
            return reply.ok.payload.to_bytes()
        err = reply.err.payload.to_bytes().decode("utf-8", "replace")
        raise RpcError(Error(code="unavailable", message=f"Zenoh error reply: {err}"), key)
    raise RpcError(
        Error(code="unavailable", message=f"no service answered on {key} within {timeout:g} s"),
        key,
    )


def get_latched(session: zenoh.Session, key: str, timeout: float = 2.0) -> dict | None:
    """What the queryable on ``key`` serves (state late joiners need), decoded; None if
    nothing answers within ``timeout`` seconds."""
    for reply in session.get(key, timeout=timeout):
        if reply.ok is not None:
            return msgspec.msgpack.decode(reply.ok.payload.to_bytes())
    return None


def call(
    session: zenoh.Session,
    key: str,
    request: Any,
    reply_type: type[T] | None = None,
    timeout: float = 10.0,
) -> T | dict:
    """Call an RPC port with a request Struct or map.

    Returns the reply decoded as ``reply_type`` when given, else as a plain dict.
    Raises RpcError when the port answers ``{"error": ...}`` or does not answer.
    """
    data = call_raw(session, key, encode(request), timeout)
    reply = msgspec.msgpack.decode(data)
    if isinstance(reply, dict) and set(reply) == {"error"}:
        raise RpcError(msgspec.convert(reply["error"], Error), key)
    if reply_type is None:
        return reply
    return msgspec.convert(reply, reply_type)
