"""RPC request/reply conventions shared by every port, and the ops every port answers.

A request is a map whose ``op`` field names the operation: each op is a ``Request``
subclass tagged with its op name, and a port's decoder is the tagged union of its ops.
Every RPC port answers ``help`` (its ops and their request fields, like a ``yarp rpc``
module), ``ping`` and ``stats`` (its process's traffic and load, for ``afford top``).
"""

from __future__ import annotations

import types
import typing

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
    received per key (and lost, from header sequence numbers), CPU seconds, memory.
    ``trace``: a label; a process started with its Python allocations traced
    (``AFFORD_TRACE_MEMORY``) writes a tracemalloc snapshot under that label into its
    data folder's ``trace/`` and names the file in the reply (``trace_file``)."""

    trace: str = ""


class StageTime(msgspec.Struct, frozen=True, kw_only=True):
    """How often a named stage of the process's work ran and the wall seconds it took."""

    count: int
    seconds: float


class StatsReply(Reply):
    """Reply to stats: cumulative counters since the process started (rates are the
    caller's to compute from two replies). ``stages``: the wall time of each named stage
    of the work (``rpc:<op>`` for every answered op, and the service's own, such as the
    Kinect's ``render``), the per-stage profile ``benchmarks/bench_collect.py`` prints.
    ``workers_cpu_seconds`` / ``workers_rss_mb``: the same of the process's live child
    processes (a learner's worker pool), which ``cpu_seconds`` and ``rss_mb`` leave out.
    ``heap_mb`` / ``heap_free_mb``: the C heap's live and spare MiB (glibc's count, or
    jemalloc's where it is preloaded; -1 elsewhere), which tell a leak from pages the
    allocator keeps; ``traced_mb``: the Python allocations alive when traced (-1 when
    not); ``trace_file``: the snapshot the request's ``trace`` label wrote."""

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
    stages: dict[str, StageTime] = {}
    workers_cpu_seconds: float = 0.0
    workers_rss_mb: float = 0.0
    heap_mb: float = -1.0
    heap_free_mb: float = -1.0
    traced_mb: float = -1.0
    trace_file: str = ""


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
    """Help entry of one op: its fields with types, allowed values and defaults (a nested
    Struct's fields follow it as ``goal.kind``, ``goal.tolerance``), and the reply type."""
    doc = " ".join((request_type.__doc__ or "").split())
    fields = _field_docs(request_type, "")
    return OpDoc(op=op_name(request_type), doc=doc, fields=fields, reply=reply_type.__name__)


def _field_docs(struct_type: type, prefix: str) -> list[FieldDoc]:
    out = []
    for info in msgspec.structs.fields(struct_type):
        required = info.default is msgspec.NODEFAULT and info.default_factory is msgspec.NODEFAULT
        default = (
            ""
            if required
            else repr(
                info.default if info.default is not msgspec.NODEFAULT else info.default_factory()
            )
        )
        name = prefix + info.encode_name
        out.append(
            FieldDoc(name=name, type=type_name(info.type), required=required, default=default)
        )
        nested = isinstance(info.type, type) and issubclass(info.type, msgspec.Struct)
        if nested and info.type.__name__ != "NDArray":  # an array's fields say nothing new
            out += _field_docs(info.type, name + ".")
        members = _tagged(info.type)  # a tagged union: its tag, then each kind's own fields
        if members:
            tag_field = members[0].__struct_config__.tag_field
            tags = " | ".join(repr(m.__struct_config__.tag) for m in members)
            out.append(FieldDoc(name=f"{name}.{tag_field}", type=tags, required=True))
        for member in members:
            config = member.__struct_config__
            out += _field_docs(member, f"{name}[{config.tag_field}={config.tag}].")
    return out


def _tagged(tp: object) -> list[type]:
    """The members of a tagged union of Structs (empty for anything else)."""
    if typing.get_origin(tp) not in (typing.Union, types.UnionType):
        return []
    members = list(typing.get_args(tp))
    if all(isinstance(m, type) and issubclass(m, msgspec.Struct) for m in members) and all(
        m.__struct_config__.tag_field for m in members
    ):
        return members
    return []


def type_name(tp: object) -> str:
    """A short readable name for a field type with its allowed values: ``list[float]``,
    ``int in [1, 5]``, ``float in (0, 30]``, ``'r' | 'l'``, ``str | None``."""
    origin = typing.get_origin(tp)
    if origin is typing.Literal:
        return " | ".join(repr(v) for v in typing.get_args(tp))
    if origin in (typing.Union, types.UnionType):
        return " | ".join(type_name(arg) for arg in typing.get_args(tp))
    if origin is typing.Annotated:
        base, *metas = typing.get_args(tp)
        text = type_name(base)
        for meta in metas:
            if isinstance(meta, msgspec.Meta):
                text += _bounds(meta)
        return text
    if isinstance(tp, type):
        return tp.__name__
    text = str(tp).replace("typing.", "")
    for prefix in ("bus_schema.", "msgspec."):
        text = text.replace(prefix, "")
    return text


def _bounds(meta: msgspec.Meta) -> str:
    parts = []
    low = meta.ge if meta.ge is not None else meta.gt
    high = meta.le if meta.le is not None else meta.lt
    if low is not None or high is not None:
        left = "[" if meta.ge is not None else "("
        right = "]" if meta.le is not None else ")"
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        parts.append(f" in {left}{lo}, {hi}{right}")
    if meta.pattern is not None:
        parts.append(f" matching {meta.pattern}")
    if meta.min_length is not None or meta.max_length is not None:
        parts.append(f" of length {meta.min_length or 0}..{meta.max_length or 'any'}")
    return "".join(parts)
