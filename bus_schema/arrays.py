"""The n-d array codec: ``{dtype, shape, data}`` with raw little-endian bytes.

A client with only ``msgpack`` builds one as
``{"dtype": "uint16", "shape": [480, 640], "data": frame.astype("<u2").tobytes()}``.
Decoding checks the dtype against a whitelist and that ``shape`` matches the byte count,
and names the field when either is wrong.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import msgspec
import numpy as np

from bus_schema.errors import BadRequest

#: dtype name on the wire -> numpy dtype (always little-endian).
DTYPES: dict[str, np.dtype] = {
    name: np.dtype(code)
    for name, code in {
        "bool": "|b1",
        "uint8": "|u1",
        "int8": "|i1",
        "uint16": "<u2",
        "int16": "<i2",
        "uint32": "<u4",
        "int32": "<i4",
        "int64": "<i8",
        "float32": "<f4",
        "float64": "<f8",
    }.items()
}

#: Largest array accepted on the wire, bytes (a 640x480 RGB frame is 0.9 MB).
MAX_BYTES = 64 * 1024 * 1024
MAX_DIMS = 8


class NDArray(msgspec.Struct, frozen=True, kw_only=True):
    """An n-d array: dtype name from ``DTYPES``, shape, C-order little-endian bytes."""

    dtype: str
    shape: list[int]
    data: bytes


def encode_array(array: np.ndarray) -> NDArray:
    """Wrap a numpy array for the wire (copies into little-endian C order if needed)."""
    array = np.asarray(array)
    name = _dtype_name(array.dtype)
    wire = np.ascontiguousarray(array, dtype=DTYPES[name])
    if wire.nbytes > MAX_BYTES:
        raise ValueError(f"array of {wire.nbytes} bytes exceeds the {MAX_BYTES}-byte limit")
    return NDArray(dtype=name, shape=list(wire.shape), data=wire.tobytes())


def decode_array(
    value: NDArray,
    field: str = "array",
    *,
    dtype: str | Sequence[str] | None = None,
    shape: Sequence[int | None] | None = None,
    finite: bool = False,
) -> np.ndarray:
    """Check ``value`` and return it as a read-only numpy array.

    ``dtype`` restricts the accepted dtype names; ``shape`` is the expected shape with
    ``None`` for a free dimension; ``finite`` rejects NaN and inf. Every failure raises
    ``BadRequest`` naming ``field``.
    """
    if value.dtype not in DTYPES:
        raise BadRequest(
            f"`{field}.dtype` must be one of {sorted(DTYPES)}, got {value.dtype!r}",
            field=f"{field}.dtype",
        )
    allowed = [dtype] if isinstance(dtype, str) else dtype
    if allowed is not None and value.dtype not in allowed:
        raise BadRequest(
            f"`{field}.dtype` must be {' or '.join(allowed)}, got {value.dtype!r}",
            field=f"{field}.dtype",
        )
    if len(value.shape) > MAX_DIMS or any(n < 0 for n in value.shape):
        raise BadRequest(
            f"`{field}.shape` must be at most {MAX_DIMS} non-negative sizes, got {value.shape}",
            field=f"{field}.shape",
        )
    np_dtype = DTYPES[value.dtype]
    expected_bytes = math.prod(value.shape) * np_dtype.itemsize
    if expected_bytes > MAX_BYTES:
        raise BadRequest(
            f"`{field}` of shape {value.shape} exceeds the {MAX_BYTES}-byte limit",
            field=f"{field}.shape",
        )
    if expected_bytes != len(value.data):
        raise BadRequest(
            f"`{field}.data` has {len(value.data)} bytes but {value.dtype} "
            f"shape {value.shape} needs {expected_bytes}",
            field=f"{field}.data",
        )
    if shape is not None:
        if len(shape) != len(value.shape) or any(
            want is not None and want != got for want, got in zip(shape, value.shape, strict=True)
        ):
            want = "x".join("N" if n is None else str(n) for n in shape)
            raise BadRequest(
                f"`{field}.shape` must be {want}, got {value.shape}", field=f"{field}.shape"
            )
    array = np.frombuffer(value.data, dtype=np_dtype).reshape(value.shape)
    if finite and array.dtype.kind == "f" and not np.isfinite(array).all():
        index = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
        raise BadRequest(
            f"`{field}` must be finite, got {array[index]} at index {list(index)}",
            field=f"{field}.data",
        )
    return array


def is_array_map(value: object) -> bool:
    """True for a plain decoded map that looks like an encoded array (used by CLI tools)."""
    return (
        isinstance(value, dict)
        and set(value) == {"dtype", "shape", "data"}
        and isinstance(value["data"], (bytes, bytearray))
    )


def _dtype_name(dtype: np.dtype) -> str:
    for name, wire in DTYPES.items():
        if dtype.kind == wire.kind and dtype.itemsize == wire.itemsize:
            return name
    raise ValueError(f"dtype {dtype} is not one of the wire dtypes {sorted(DTYPES)}")
