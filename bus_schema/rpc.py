"""RPC request/reply conventions shared by every port, and the ops every port answers.

A request is a map whose ``op`` field names the operation: each op is a ``Request``
subclass tagged with its op name, and a port's decoder is the tagged union of its ops.
Every RPC port answers ``help`` (its ops and their request fields, like a ``yarp rpc``
module), ``ping`` and ``stats`` (its process's traffic and load, for ``afford top``).
"""

from __future__ import annotations

import msgspec


class Request(
    msgspec.Struct, frozen=True, kw_only=True, tag_field="op", forbid_unknown_fields=True
):
    """Base of every RPC request. Subclass with ``tag="<op>"``; the docstring is its help."""


class Reply(msgspec.Struct, frozen=True, kw_only=True):
    """Base of every RPC reply map."""


class Ping(Request, tag="ping"):
    """Answer at once: a liveness and round-trip check."""

    payload: bytes = b""


class Pong(Reply):
    """Reply to ping: who answered, their monotonic clock, the payload echoed back."""

    service: str
    instance: str
    time: float
    payload: bytes = b""


class Help(Request, tag="help"):
    """List the operations of this port and the fields of each request."""


class Stats(Request, tag="stats"):
    """The process's counters: RPC requests and time spent, messages published and
    received per key (and lost, from header sequence numbers), CPU seconds, memory."""


class StatsReply(Reply):
    """Reply to stats: cumulative counters since the process started (rates are the
    caller's to compute from two replies)."""

    service: str
    instance: str
    pid: int
    uptime: float
    cpu_seconds: float
    rss_mb: float
    threads: int
    rpc_requests: int
    rpc_failures: int
    rpc_seconds: float
    rpc_max_ms: float
    published: dict[str, int]
    received: dict[str, int]
    lost: dict[str, int]


class FieldDoc(msgspec.Struct, frozen=True, kw_only=True):
    name: str
    type: str
    required: bool
    default: str = ""


class OpDoc(msgspec.Struct, frozen=True, kw_only=True):
    op: str
    doc: str
    fields: list[FieldDoc]
    reply: str


class HelpReply(Reply):
    """Reply to help: the port's key, its service and its operations."""

    key: str
    service: str
    ops: list[OpDoc]


def op_name(request_type: type[Request]) -> str:
    """The op tag of a request type."""
    tag = request_type.__struct_config__.tag
    if not isinstance(tag, str):
        raise TypeError(f"{request_type.__name__} has no string op tag")
    return tag


def describe_op(request_type: type[Request], reply_type: type) -> OpDoc:
    """Help entry of one op: its fields with types and defaults, and the reply type."""
    fields = []
    for info in msgspec.structs.fields(request_type):
        required = info.default is msgspec.NODEFAULT and info.default_factory is msgspec.NODEFAULT
        default = (
            ""
            if required
            else repr(
                info.default if info.default is not msgspec.NODEFAULT else info.default_factory()
            )
        )
        fields.append(
            FieldDoc(
                name=info.encode_name, type=type_name(info.type), required=required, default=default
            )
        )
    doc = " ".join((request_type.__doc__ or "").split())
    return OpDoc(op=op_name(request_type), doc=doc, fields=fields, reply=reply_type.__name__)


def type_name(tp: object) -> str:
    """A short readable name for a field type (``list[float]``, ``str | None``)."""
    if isinstance(tp, type):
        return tp.__name__
    text = str(tp).replace("typing.", "")
    for prefix in ("bus_schema.", "msgspec."):
        text = text.replace(prefix, "")
    return text
