"""Decoding what perception reads off the bus: a depth frame's map and the calibration's
transform, each checked (shared by the service and ``afford view``)."""

from __future__ import annotations

import numpy as np

from bus_schema.errors import BadRequest
from services.common.transform import transform_matrix  # noqa: F401 (its callers import it here)

SHAPE = (480, 640)


def depth_array(frame: dict, field: str = "depth") -> np.ndarray:
    """A depth map of a decoded frame; BadRequest naming the field when it is not 480x640."""
    d = frame[field]
    if d.get("dtype") != "uint16" or list(d.get("shape", [])) != list(SHAPE):
        raise BadRequest(
            f"`{field}` must be uint16 {SHAPE}, got {d.get('dtype')} {d.get('shape')}", field
        )
    if len(d["data"]) != SHAPE[0] * SHAPE[1] * 2:
        raise BadRequest(f"`{field}.data` has {len(d['data'])} bytes", f"{field}.data")
    return np.frombuffer(d["data"], "<u2").reshape(SHAPE)
