"""Messages of the calibration service: the camera-to-robot transform and the calibrate op."""

from __future__ import annotations

from typing import Annotated

import msgspec

from bus_schema.header import Message
from bus_schema.registry import Port, register
from bus_schema.rpc import Reply, Request


class Transform(Message):
    """camera_to_robot: 4x4 row-major (16 values) taking points in the depth camera's
    optical frame (x right, y down, z forward; m) to the robot base frame (m).
    rms: root-mean-square residual of the fit (m) over ``markers`` correspondences;
    calibrated_at: wall-clock time (s since the epoch) of the fit; valid: False until the
    first calibration."""

    SCHEMA = "calibration.Transform"
    VERSION = 1
    camera_to_robot: list[float]
    rms: float
    markers: int
    calibrated_at: float
    valid: bool


class Calibrate(Request, tag="calibrate"):
    """Move the hands through ``poses`` (each [hand, x, y, z]: hand 0 right, 1 left; m,
    robot frame; empty: the default set), find the LED markers in Kinect frames and fit
    the rigid camera-to-robot transform (Kabsch). A fit whose rms residual exceeds
    ``max_rms`` (m) is refused and the previous calibration kept: an object in front of the
    markers, or an arm left mid-behavior, gives a wrong fit that would mislead perception."""

    poses: list[list[float]] = []
    max_rms: Annotated[float, msgspec.Meta(gt=0, le=1)] = 0.01


class CalibrateReply(Reply):
    camera_to_robot: list[float]
    rms: float
    markers: int
    rejected: int
    seen: dict[str, int]


CALIBRATION_RPC = register(
    Port(
        name="calibration.rpc",
        template="{robot}/calibration[/{instance}]/rpc",
        kind="rpc",
        service="calibration",
        users=("experiment",),
        doc="calibrate: move the arm, find the markers, fit the camera-to-robot transform",
        ops={Calibrate: CalibrateReply},
    )
)
CALIBRATION_TRANSFORM = register(
    Port(
        name="calibration.transform",
        template="{robot}/calibration[/{instance}]/transform",
        kind="queryable",
        service="calibration",
        users=("perception", "console"),
        doc="the latest camera-to-robot transform (served to late joiners; published on change)",
        message=Transform,
    )
)
