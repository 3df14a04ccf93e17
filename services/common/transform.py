"""The calibration's camera-to-robot transform as a matrix, for every service that reads it
(perception, the console) and the CLI's viewer; the pinhole intrinsics they project with."""

from __future__ import annotations

import logging
from typing import Protocol

import numpy as np
import zenoh

from bus_schema.calibration import Transform
from bus_schema.codec import Codec
from bus_schema.errors import BadRequest
from services.common.client import get_latched


class Pinhole(Protocol):
    """Pinhole intrinsics in pixels: the Kinect's CameraInfo on the bus, or its model
    (services/kinect/model.py) where a tool renders without the bus."""

    @property
    def fx(self) -> float: ...
    @property
    def fy(self) -> float: ...
    @property
    def cx(self) -> float: ...
    @property
    def cy(self) -> float: ...


def transform_matrix(message: Transform | None) -> np.ndarray | None:
    """The 4x4 camera-to-robot matrix of a calibration Transform, or None when there is
    none, it is not valid (no calibration yet), or it is not 16 finite numbers."""
    if message is None or not message.valid:
        return None
    matrix = np.array(message.camera_to_robot, dtype=float)
    if matrix.size != 16 or not np.isfinite(matrix).all():
        return None
    return matrix.reshape(4, 4)


TRANSFORM: Codec[Transform] = Codec(Transform)


def transform_of(payload: bytes, key: str, log: logging.Logger) -> np.ndarray | None:
    """The matrix of a Transform message's bytes (the calibration's stream on ``key``);
    None, with a warning, when they are not a valid Transform."""
    try:
        return _valid(transform_matrix(TRANSFORM.decode(payload)), key, log)
    except BadRequest as exc:
        log.warning("%s: ignoring a bad transform: %s", key, exc)
        return None


def fetch_transform(
    session: zenoh.Session, key: str, log: logging.Logger, timeout: float = 2.0
) -> np.ndarray | None:
    """The matrix of what the calibration serves on ``key`` (a late joiner's first
    transform); None when nothing answers or it is no valid Transform (warned)."""
    try:
        message = get_latched(session, key, Transform, timeout)
    except BadRequest as exc:
        log.warning("%s: ignoring a bad transform: %s", key, exc)
        return None
    return None if message is None else _valid(transform_matrix(message), key, log)


def _valid(matrix: np.ndarray | None, key: str, log: logging.Logger) -> np.ndarray | None:
    if matrix is None:
        log.warning("%s: ignoring an invalid transform (no calibration yet?)", key)
    return matrix
