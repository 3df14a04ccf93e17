"""The one error reply every RPC port can return.

On the wire a failed request is answered with ``{"error": {"code", "field", "message"}}``.
``code`` is one of ``CODES``; ``field`` is a dotted path into the request
(``goal.features[3]``), ``"op"`` for an unknown operation, ``"payload"`` when the bytes
are not MessagePack at all, or ``""`` when no single field is to blame.
"""

from __future__ import annotations

import msgspec

#: Every error code a port may answer with, and what it means.
CODES: dict[str, str] = {
    "bad_request": "the request did not decode or failed validation (see field)",
    "not_found": "the request names something that does not exist (object id, model, instance)",
    "unreachable": "the robot cannot do what was asked (out of reach, impossible goal)",
    "not_ready": "the service is not in a state to answer yet (no model trained, no calibration)",
    "conflict": "the request conflicts with the current state (already running, duplicate id)",
    "timeout": "a dependency did not answer in time",
    "storage": "the service could not keep what it was given (a full disk, a refused store); "
    "nothing of the request was stored",
    "unavailable": "no service answered on the key",
    "aborted": "the work was cut off before it finished (a worker process died); nothing of it "
    "was kept and the same request can be sent again",
    "internal": "an unexpected failure inside the service; it is logged with its traceback",
}


class Error(msgspec.Struct, frozen=True, kw_only=True):
    """What went wrong with a request: a code from ``CODES``, the field, a sentence."""

    code: str
    field: str = ""
    message: str = ""


class ErrorReply(msgspec.Struct, frozen=True, kw_only=True):
    """The reply map of a failed request: ``{"error": {...}}``."""

    error: Error


class RequestError(Exception):
    """Raised by a handler to answer with an Error reply.

    Domain code raises a subclass (or this class with a code) and the RPC server turns it
    into ``{"error": {...}}``; nothing else about the exception reaches the wire.
    """

    code = "bad_request"

    def __init__(self, message: str, field: str = "", code: str | None = None):
        super().__init__(message)
        self.field = field
        self.message = message
        if code is not None:
            self.code = code
        if self.code not in CODES:
            raise ValueError(f"unknown error code {self.code!r}")

    def to_error(self) -> Error:
        return Error(code=self.code, field=self.field, message=self.message)


class BadRequest(RequestError):
    code = "bad_request"


class NotFound(RequestError):
    code = "not_found"


class Unreachable(RequestError):
    code = "unreachable"


class NotReady(RequestError):
    code = "not_ready"


class RpcError(Exception):
    """Raised on the client side when a port answers with an Error reply (or none at all)."""

    def __init__(self, error: Error, key: str = ""):
        where = f" from {key}" if key else ""
        field = f" [{error.field}]" if error.field else ""
        super().__init__(f"{error.code}{field}{where}: {error.message}")
        self.error = error
        self.key = key

    @property
    def code(self) -> str:
        return self.error.code

    @property
    def field(self) -> str:
        return self.error.field

    @property
    def message(self) -> str:
        """The error's own words, without the code and key (what a user is told)."""
        return self.error.message
