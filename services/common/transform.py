"""The calibration's camera-to-robot transform as a matrix, for every service that reads it
(perception, the console) and the CLI's viewer."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np


def transform_matrix(message: Mapping | None) -> np.ndarray | None:
    """The 4x4 camera-to-robot matrix of a decoded calibration Transform, or None when
    there is none, it is not valid, or it is not 16 finite numbers."""
    if not message or not message.get("valid"):
        return None
    matrix = np.array(message.get("camera_to_robot", []), dtype=float)
    if matrix.size != 16 or not np.isfinite(matrix).all():
        return None
    return matrix.reshape(4, 4)
