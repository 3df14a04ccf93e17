"""Start the Kinect emulator: ``python -m services.kinect`` (one per simulator instance).

Mirrors ``icub/sim[/<i>]/scene`` and ``.../state``; publishes ``icub/kinect[/<i>]/depth``
and ``.../rgb``; serves ``.../info`` and ``.../rpc``.
"""

from __future__ import annotations

import dataclasses
import sys

from services.common.config import ServiceConfig, load_config
from services.common.node import run_service
from services.kinect.mirror import RENDERERS
from services.kinect.model import EYE, TARGET
from services.kinect.service import Kinect


@dataclasses.dataclass(frozen=True)
class KinectConfig(ServiceConfig):
    """camera_eye / camera_target: 'x,y,z' in metres, robot frame (the camera stands across
    the table from the robot, above it, looking at the workspace); rate_hz: stream rate;
    renderer: raycast (CPU ray casting, the default), egl or tiny (pybullet's EGL or
    TinyRenderer); seed: the noise's seed."""

    camera_eye: str = ",".join(map(str, EYE))
    camera_target: str = ",".join(map(str, TARGET))
    rate_hz: float = 30.0
    renderer: str = "raycast"
    seed: int = 0


def triple(text: str, name: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3:
        raise SystemExit(f"kinect: AFFORD_{name.upper()} must be 'x,y,z' in metres, got {text!r}")
    return values


def main() -> int:
    config = load_config(KinectConfig, "kinect")
    eye = triple(config.camera_eye, "camera_eye")
    target = triple(config.camera_target, "camera_target")
    if config.renderer not in RENDERERS:
        raise SystemExit(
            f"kinect: AFFORD_RENDERER must be one of {RENDERERS}, got {config.renderer!r}"
        )
    return run_service(
        "kinect",
        config,
        lambda node: Kinect(node, eye, target, config.rate_hz, config.renderer, config.seed),
    )


if __name__ == "__main__":
    sys.exit(main())
