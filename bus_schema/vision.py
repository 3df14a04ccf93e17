"""Messages of the Kinect emulator: depth and RGB frames, camera info, grab and camera moves.

Depth is uint16 millimetres (0 = no reading), 480 x 640, along the optical axis. The camera's
optical frame is x right, y down, z forward (pixels: u right, v down).
"""

from __future__ import annotations

from typing import Annotated

import msgspec

from bus_schema.arrays import NDArray
from bus_schema.header import Message
from bus_schema.registry import Port, register
from bus_schema.rpc import Reply, Request


class CameraInfo(Reply):
    """Pinhole intrinsics (pixels) of the depth camera and the image size."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int


class DepthFrame(Message):
    SCHEMA = "kinect.Depth"
    VERSION = 1
    depth: NDArray
    info: CameraInfo


class RgbFrame(Message):
    SCHEMA = "kinect.Rgb"
    VERSION = 1
    rgb: NDArray
    info: CameraInfo


class NoiseModel(Reply):
    """sigma_z(z) = axial_a + axial_b (z - axial_z0)^2 m; lateral_px; disparity steps of
    subpixel px over a baseline (m); readings only within [min_range, max_range] m."""

    axial_a: float
    axial_b: float
    axial_z0: float
    lateral_px: float
    baseline: float
    subpixel: float
    min_range: float
    max_range: float


class KinectInfo(Reply):
    """What the Kinect is: intrinsics, field of view (deg), noise model, renderer, rate;
    renders: images rendered since start (the stream renders only while it has
    subscribers, and reuses the last image while the scene stands still)."""

    info: CameraInfo
    fov: list[float]
    noise: NoiseModel
    renderer: str
    rate_hz: float
    renders: int = 0


class Grab(Request, tag="grab"):
    """One frame of the scene at sim time >= ``min_sim_time`` (s; -1: the latest state),
    waiting up to ``wait`` s for the simulator's state to get there. ``seed`` >= 0 draws the
    frame's noise from that seed (the same scene and seed give the same frame); -1, the
    Kinect's own running generator. ``rgb`` false: the reply's colour image is empty
    (0 x 0 x 3), for a client that reads the depth alone (perception)."""

    min_sim_time: float = -1.0
    noise: bool = True
    wait: Annotated[float, msgspec.Meta(gt=0, le=60)] = 5.0
    seed: Annotated[int, msgspec.Meta(ge=-1, le=2**63 - 1)] = -1
    rgb: bool = True


class GrabReply(Reply):
    sim_time: float
    depth: NDArray
    rgb: NDArray
    info: CameraInfo


class MoveCamera(Request, tag="move_camera"):
    """Put the camera at ``eye`` looking at ``target`` (m, robot frame): a bumped tripod.
    Calibration has to find it again; nothing else is told."""

    eye: list[float]
    target: list[float]


class MoveCameraReply(Reply):
    eye: list[float]
    target: list[float]


KINECT_RPC = register(
    Port(
        name="kinect.rpc",
        template="{robot}/kinect[/{instance}]/rpc",
        kind="rpc",
        service="kinect",
        users=("calibration", "perception"),
        doc="grab one frame of a known sim time; move the camera",
        ops={Grab: GrabReply, MoveCamera: MoveCameraReply},
    )
)
KINECT_DEPTH = register(
    Port(
        name="kinect.depth",
        template="{robot}/kinect[/{instance}]/depth",
        kind="stream",
        service="kinect",
        users=("perception", "console"),
        doc="uint16 mm depth 480x640 with camera info, up to 30 Hz",
        message=DepthFrame,
        congestion="drop",
    )
)
KINECT_RGB = register(
    Port(
        name="kinect.rgb",
        template="{robot}/kinect[/{instance}]/rgb",
        kind="stream",
        service="kinect",
        users=("console",),
        doc="uint8 RGB 480x640x3, with every depth frame",
        message=RgbFrame,
        congestion="drop",
    )
)
KINECT_INFO = register(
    Port(
        name="kinect.info",
        template="{robot}/kinect[/{instance}]/info",
        kind="queryable",
        service="kinect",
        users=("calibration",),
        doc="intrinsics, field of view, noise model, renderer",
        message=KinectInfo,
    )
)
