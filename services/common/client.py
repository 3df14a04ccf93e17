"""Calling RPC ports: the typed ``Client`` (every op of the contract as a method that
returns its reply Struct) and the plain ``call`` under it; Error replies are raised as
``RpcError`` (code, field, message)."""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from typing import Any, TypeVar

import msgspec
import zenoh

from bus_schema import keys, registry
from bus_schema.codec import Codec, encode
from bus_schema.errors import Error, RequestError, RpcError
from bus_schema.rpc import op_name
from services.common.bus import close_session, open_session

T = TypeVar("T")
Observer = Callable[[str, float, "str | None"], None]  # (op, seconds, error code or None)


#: s: a query that no queryable matches ends within this (measured: under 5 ms on loopback)
QUERY_SETTLE = 0.05


def call_raw(session: zenoh.Session, key: str, payload: bytes, timeout: float = 10.0) -> bytes:
    """Send ``payload`` as a query on ``key``; return the first reply's bytes.

    Raises RpcError ``unavailable`` when nothing answers within ``timeout`` seconds, or when
    the query ends with no reply before that: the service answering it went away (stopped
    or crashed mid-op: Zenoh ends a query whose queryable's session is gone).
    """
    started = time.monotonic()
    for reply in session.get(key, payload=payload, timeout=timeout):
        if reply.ok is not None:
            return reply.ok.payload.to_bytes()
        err = reply.err.payload.to_bytes().decode("utf-8", "replace")
        raise RpcError(Error(code="unavailable", message=f"Zenoh error reply: {err}"), key)
    took = time.monotonic() - started
    if took >= 0.9 * timeout:
        why = f"no service answered on {key} within {timeout:g} s"
    elif took > QUERY_SETTLE:  # a queryable took the query, then its session ended
        why = f"the service answering {key} went away after {took:.1f} s (stopped or crashed)"
    else:  # Zenoh ends a query that no queryable matches at once (and one whose service
        # went away within QUERY_SETTLE of the query: not served then either)
        why = f"no service serves {key} (is it up? `afford status`)"
    raise RpcError(Error(code="unavailable", message=why), key)


def get_latched(session: zenoh.Session, key: str, type_: Any, timeout: float = 2.0) -> Any:
    """What the queryable on ``key`` serves (state late joiners need) decoded as ``type_``
    (a message Struct; ``Any`` for whatever it is, as the CLI's ``get`` prints it); None if
    nothing answers within ``timeout`` seconds. Raises BadRequest naming the first bad
    field when the value served is not a ``type_``."""
    for reply in session.get(key, timeout=timeout):
        if reply.ok is not None:
            return _codec(type_).decode(reply.ok.payload.to_bytes())
    return None


@functools.cache
def _codec(type_: Any) -> Codec:
    return Codec(type_, finite=type_ is not Any)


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


def relay(exc: RpcError, message: str = "", field: str | None = None) -> RequestError:
    """A dependency's Error reply as this service's own: ``not_ready`` and ``not_found``
    pass through with their field (the user has something to do, or named something that
    is not there), anything else is ``unavailable``. The message names the port, or is
    ``message`` where the service says it in its own words; ``field`` replaces the
    dependency's."""
    code = exc.code if exc.code in ("not_ready", "not_found") else "unavailable"
    text = message or f"{exc.key}: {exc.error.message}"
    return RequestError(text, code=code, field=exc.field if field is None else field)


class Op:
    """One operation of a port, called with the request's fields as keywords.

    ``timeout`` (seconds) is the one keyword that is not a request field; the reply comes
    back as the op's reply Struct, an Error reply as RpcError (code, field, message).
    """

    def __init__(self, port: PortClient, request_type: type, reply_type: type):
        self.port = port
        self.request_type = request_type
        self.reply_type = reply_type
        self.__doc__ = request_type.__doc__

    def __call__(self, *, timeout: float | None = None, **fields: Any) -> Any:
        try:
            request = self.request_type(**fields)
        except TypeError as exc:  # an unknown or missing field: name it as the wire would
            raise RpcError(
                Error(code="bad_request", message=f"{self.request_type.__name__}: {exc}"),
                self.port.key,
            ) from None
        observer = self.port.observer
        started = time.perf_counter()
        try:
            reply = call(
                self.port.session,
                self.port.key,
                request,
                self.reply_type,
                timeout=self.port.timeout if timeout is None else timeout,
            )
        except RpcError as exc:
            if observer is not None:
                observer(self.name, time.perf_counter() - started, exc.code)
            if self.port.errors is None:
                raise
            raise self.port.errors(exc) from None
        if observer is not None:
            observer(self.name, time.perf_counter() - started, None)
        return reply

    @property
    def name(self) -> str:
        """``port.op`` without the instance: ``sim.act``, ``affordance.record``."""
        return f"{self.port.port.name.removesuffix('.rpc')}.{op_name(self.request_type)}"

    def __repr__(self) -> str:
        return f"<op {self.port.key} {self.request_type.__struct_config__.tag}>"


class PortClient:
    """The ops of one RPC port as methods: ``port.act(behavior="push-left", object=1)``."""

    def __init__(
        self,
        session: zenoh.Session,
        key: str,
        port: Any,
        timeout: float,
        errors: Callable[[RpcError], Exception] | None = None,
        observer: Observer | None = None,
    ):
        self.session = session
        self.key = key
        self.port = port
        self.timeout = timeout
        self.errors = errors
        self.observer = observer
        self.ops = {op_name(q): Op(self, q, r) for q, r in port.ops.items()}

    def __getattr__(self, name: str) -> Op:
        ops = self.__dict__.get("ops", {})
        if name in ops:
            return ops[name]
        raise AttributeError(f"{self.key} has no op {name!r}; ops: {sorted(ops)}")

    def __dir__(self) -> list[str]:
        return [*super().__dir__(), *self.ops]


class Client:
    """Every RPC port of the contract (``bus_schema``'s registry) as typed calls.

    ``Client(session)`` or ``Client("tcp/127.0.0.1:7447")`` (opens and owns a session);
    ``client.sim.act(behavior="push-left", object=1)`` returns an ``ActReply``;
    ``client.of("1").sim`` is worker 1's simulator (the ports with an instance segment).
    Attribute names are the ports' names before ``.rpc``: router, sim, kinect, calibration,
    perception, affordance, concept, planner, language. ``errors``: what an RpcError is
    turned into (a service passes ``relay``, so a dependency's failure is its own reply).
    ``observer(op, seconds, error_code)`` is told of every call (error_code None when it
    succeeded): the collector's latency figures.
    """

    def __init__(
        self,
        session: zenoh.Session | str,
        robot: str = "",
        instance: str | None = None,
        timeout: float = 30.0,
        errors: Callable[[RpcError], Exception] | None = None,
        observer: Observer | None = None,
    ):
        self._owned = isinstance(session, str)
        if isinstance(session, str):
            session = open_session(session)
        self.session = session
        self.robot = robot or keys.ROBOT
        self.instance = instance or None
        self.timeout = timeout
        self.errors = errors
        self.observer = observer
        self._ports: dict[tuple[str, str | None], PortClient] = {}

    def port(self, name: str, instance: str | None = None) -> PortClient:
        """The RPC port ``name`` (``sim`` or ``sim.rpc``) of ``instance`` (default: this
        client's, for the ports that have instances; a port that serves every worker, such
        as the concept service's, is the one port whatever the client's worker)."""
        name = name.removesuffix(".rpc")
        port = registry.get(f"{name}.rpc")
        shared = "[/{instance}]" not in port.template
        if shared and instance:
            raise ValueError(f"{port.name} has no instances (it serves every worker)")
        inst = None if shared else self.instance if instance is None else (instance or None)
        cached = self._ports.get((name, inst))
        if cached is not None:
            return cached
        template = port.template.replace("{robot}", self.robot)
        template = template.replace("[/{instance}]", f"/{inst}" if inst else "")
        client = PortClient(self.session, template, port, self.timeout, self.errors, self.observer)
        self._ports[(name, inst)] = client
        return client

    def __getattr__(self, name: str) -> PortClient:
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self.port(name)
        except KeyError:
            raise AttributeError(f"no RPC port {name}.rpc in the contract") from None

    def of(self, instance: str | None) -> Client:
        """The same client for another worker instance ('' or None: the main one)."""
        return Client(self.session, self.robot, instance, self.timeout, self.errors, self.observer)

    def observed(self, observer: Observer) -> Client:
        """The same client (same session), telling ``observer`` of every call."""
        return Client(self.session, self.robot, self.instance, self.timeout, self.errors, observer)

    def close(self) -> None:
        if self._owned:
            close_session(self.session, 5.0)

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()
