"""A depth frame's map, checked (shared by the service and ``afford view``)."""

from __future__ import annotations

import numpy as np

from bus_schema.arrays import decode_array
from bus_schema.vision import DepthFrame

SHAPE = (480, 640)


def depth_array(frame: DepthFrame) -> np.ndarray:
    """The frame's depth map (mm); BadRequest naming the field when it is not uint16
    480x640."""
    return decode_array(frame.depth, "depth", dtype="uint16", shape=SHAPE)
