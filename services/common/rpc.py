"""An RPC port served on a Zenoh queryable.

Queries are decoded with the port's typed decoder (the tagged union of its ops) and
answered from a thread pool, so a slow op does not block other queries and nothing ever
raises into Zenoh's callback thread. Bad input gets ``{"error": {...}}`` naming the field;
a domain exception gets its own code; anything else ``internal``, logged with traceback.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor
from functools import reduce
from operator import or_
from typing import Any

import zenoh

from bus_schema.codec import Codec, encode, error_bytes
from bus_schema.errors import Error, RequestError
from bus_schema.registry import Port
from bus_schema.rpc import (
    Help,
    HelpReply,
    Ping,
    Pong,
    Request,
    Stats,
    StatsReply,
    describe_op,
    op_name,
)
from services.common import stats

Handler = Callable[[Any], Any]

log = logging.getLogger("afford.rpc")


class RpcServer:
    """Serve ``port`` on ``key`` with one handler per op.

    handlers: request type -> function(request) -> reply Struct or map. ``help`` and
    ``ping`` are answered here. errors: extra exception type -> error code, for domain
    exceptions that do not subclass RequestError.
    """

    def __init__(
        self,
        session: zenoh.Session,
        key: str,
        port: Port,
        handlers: Mapping[type[Request], Handler],
        *,
        service: str,
        instance: str,
        errors: Mapping[type[Exception], str] | None = None,
        workers: int = 8,
    ):
        if port.kind != "rpc":
            raise ValueError(f"port {port.name} is a {port.kind} port, not rpc")
        self.key = key
        self.port = port
        self.service = service
        self.instance = instance
        self.errors = dict(errors or {})
        self.handlers: dict[type[Request], Handler] = {
            Help: self._help,
            Ping: self._ping,
            Stats: self._stats,
        }
        self.handlers.update(handlers)
        missing = set(port.ops) - set(self.handlers)
        extra = set(self.handlers) - set(port.ops)
        if missing or extra:
            raise ValueError(
                f"{port.name}: ops without handler {[op_name(t) for t in missing]}, "
                f"handlers without registered op {[op_name(t) for t in extra]}"
            )
        self.codec: Codec[Request] = Codec(reduce(or_, port.ops))
        self._pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix=f"rpc-{service}")
        self._queryable = session.declare_queryable(key, self._on_query, complete=True)
        log.info("serving %s (%s)", key, ", ".join(port.op_names()))

    def _on_query(self, query: zenoh.Query) -> None:
        """Zenoh callback thread: hand the query to the pool and return at once."""
        try:
            payload = query.payload.to_bytes() if query.payload is not None else b""
            self._pool.submit(self._serve, query, payload)
        except Exception:  # pool shut down while stopping, or a broken query
            log.exception("%s: could not queue a query", self.key)

    def _serve(self, query: zenoh.Query, payload: bytes) -> None:
        try:
            query.reply(self.key, self.answer(payload))
        except Exception:
            log.exception("%s: could not send a reply", self.key)
        finally:
            query.drop()

    def answer(self, payload: bytes) -> bytes:
        """Decode one request, run its handler, encode the reply (or the Error)."""
        started = time.perf_counter()
        error: Error | None = None
        op = "undecoded"
        try:
            if not payload:
                raise RequestError(
                    "empty request; send a map whose `op` names an operation (`help` lists them)",
                    field="payload",
                )
            request = self.codec.decode(payload)
            op = type(request).__struct_config__.tag
            reply = encode(self.handlers[type(request)](request))
        except RequestError as exc:
            error = exc.to_error()
        except Exception as exc:
            error = self._map_exception(exc)
        seconds = time.perf_counter() - started
        stats.answered(seconds, error is not None)
        stats.add_stage(f"rpc:{op}", seconds)
        if error is not None:
            log.info("%s: %s [%s] %s", self.key, error.code, error.field, error.message)
            return error_bytes(error)
        log.debug("%s: answered in %.1f ms", self.key, 1e3 * (time.perf_counter() - started))
        return reply

    def _map_exception(self, exc: Exception) -> Error:
        for exc_type, code in self.errors.items():
            if isinstance(exc, exc_type):
                return Error(code=code, field=getattr(exc, "field", ""), message=str(exc))
        log.exception("%s: internal error", self.key)
        return Error(code="internal", message=f"{type(exc).__name__}: {exc}")

    def _help(self, _: Help) -> HelpReply:
        ops = [describe_op(req, rep) for req, rep in self.port.ops.items()]
        return HelpReply(key=self.key, service=self.service, ops=ops)

    def _ping(self, request: Ping) -> Pong:
        return Pong(
            service=self.service,
            instance=self.instance,
            time=time.monotonic(),
            payload=request.payload,
        )

    def _stats(self, req: Stats) -> StatsReply:
        return stats.snapshot(self.service, self.instance, req.trace)

    def undeclare(self) -> None:
        """Stop taking queries, then let the ones in flight finish."""
        try:
            self._queryable.undeclare()
        finally:
            self._pool.shutdown(wait=True, cancel_futures=False)
