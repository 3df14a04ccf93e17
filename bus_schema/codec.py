"""Typed MessagePack encoding and decoding with errors that name the offending field.

The wire is plain MessagePack: msgspec Structs encode to maps, so a peer with only the
``msgpack`` package reads and writes every message. Decoders and encoders are built once
per type (``Codec``) and reused.
"""

from __future__ import annotations

import math
import re
import types as pytypes
import typing
from typing import Any, Generic, TypeVar

import msgspec

from bus_schema.errors import BadRequest, Error, ErrorReply

T = TypeVar("T")

_AT = re.compile(r" - at `\$(?P<path>[^`]*)`$")
_MISSING = re.compile(r"missing required field `(?P<name>[^`]+)`")
_UNKNOWN = re.compile(r"unknown field `(?P<name>[^`]+)`")

_encoder = msgspec.msgpack.Encoder()


def encode(message: Any) -> bytes:
    """Encode a Struct, dict or list as MessagePack."""
    return _encoder.encode(message)


def error_bytes(error: Error) -> bytes:
    return _encoder.encode(ErrorReply(error=error))


class Codec(Generic[T]):
    """Decoder for one message type (or a tagged union of request types).

    ``decode`` raises ``BadRequest`` whose ``field`` is the path of the first bad value:
    ``"payload"`` for bytes that are not MessagePack, ``"op"`` for an unknown operation,
    ``"goal.features[3]"`` for a wrong type, a missing field, a non-finite number.
    """

    def __init__(self, type_: Any, *, finite: bool = True):
        self.type = type_
        self.finite = finite
        self._decoder = msgspec.msgpack.Decoder(type_)

    def decode(self, data: bytes) -> T:
        try:
            value = self._decoder.decode(data)
        except msgspec.ValidationError as exc:
            raise bad_request_from(exc, self.type) from None
        except msgspec.DecodeError as exc:
            raise BadRequest(f"not valid MessagePack: {exc}", field="payload") from None
        if self.finite:
            path = find_nonfinite(value)
            if path is not None:
                field, bad = path
                raise BadRequest(f"`{field}` must be a finite number, got {bad}", field=field)
        return value


def bad_request_from(exc: msgspec.ValidationError, type_: Any = None) -> BadRequest:
    """Turn msgspec's ``... - at `$.a.b[2]``` message into a BadRequest naming ``a.b[2]``;
    a value outside a ``Literal`` gets the allowed values (looked up in ``type_``)."""
    text = str(exc)
    path = ""
    match = _AT.search(text)
    if match:
        path = match.group("path").lstrip(".")
        text = text[: match.start()]
    for pattern in (_MISSING, _UNKNOWN):
        named = pattern.search(text)
        if named:
            path = f"{path}.{named.group('name')}" if path else named.group("name")
            break
    if path == "op" and text.startswith("Invalid value"):
        text = (
            f'unknown op {text.removeprefix("Invalid value ")}; send {{"op": "help"}} to list them'
        )
    elif path == "" and text.startswith("Expected `object`"):
        text = f"a request must be a map with an `op` field: {text}"
        path = "payload"
    if text.startswith(("Invalid enum value", "Invalid value")) and type_ is not None:
        allowed = _literal_at(type_, path)
        if allowed:
            text += f"; allowed: {', '.join(repr(v) for v in allowed)}"
    field = path or "payload"
    return BadRequest(f"`{field}`: {text}" if not text.startswith("`") else text, field=field)


def _members(tp: Any) -> list:
    """A type with its Annotated, list and union layers taken off: the types inside."""
    origin = typing.get_origin(tp)
    if origin in (typing.Annotated, list):
        return _members(typing.get_args(tp)[0])
    if origin in (typing.Union, pytypes.UnionType):
        return [m for arg in typing.get_args(tp) for m in _members(arg)]
    return [tp]


def _literal_at(type_: Any, path: str) -> tuple | None:
    """The allowed values at ``path`` (``goal.kind``) in a Struct type or a union of them
    (list indices skipped): a ``Literal``'s values, or a tagged union's tags; or None."""
    types = _members(type_)
    *parents, last = re.sub(r"\[\d+\]", "", path).split(".")
    for name in parents:
        types = [
            m
            for tp in types
            if isinstance(tp, type) and issubclass(tp, msgspec.Struct)
            for info in msgspec.structs.fields(tp)
            if info.encode_name == name
            for m in _members(info.type)
        ]
    structs = [tp for tp in types if isinstance(tp, type) and issubclass(tp, msgspec.Struct)]
    tags = tuple(
        dict.fromkeys(  # in order, once each (two ops may share a goal type)
            tp.__struct_config__.tag for tp in structs if tp.__struct_config__.tag_field == last
        )
    )
    if tags:
        return tags
    for tp in structs:
        for info in msgspec.structs.fields(tp):
            if info.encode_name == last:
                for m in _members(info.type):
                    if typing.get_origin(m) is typing.Literal:
                        return typing.get_args(m)
    return None


def find_nonfinite(value: Any, path: str = "") -> tuple[str, float] | None:
    """Path and value of the first NaN or infinity in a decoded message, or None.

    Walks Structs, lists, tuples and dicts; bytes are not inspected (arrays check their
    own data with ``decode_array(finite=True)``).
    """
    if isinstance(value, float):
        return None if math.isfinite(value) else (path or "value", value)
    if isinstance(value, msgspec.Struct):
        for name in value.__struct_fields__:
            found = find_nonfinite(getattr(value, name), f"{path}.{name}" if path else name)
            if found:
                return found
    elif isinstance(value, (list, tuple)):
        for i, item in enumerate(value):
            found = find_nonfinite(item, f"{path}[{i}]")
            if found:
                return found
    elif isinstance(value, dict):
        for key, item in value.items():
            found = find_nonfinite(item, f"{path}.{key}" if path else str(key))
            if found:
                return found
    return None
