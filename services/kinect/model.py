"""The Kinect v1 depth camera model: intrinsics, pose, and the noise of its depth readings.

Sources:
- Intrinsics: about 580 px focal length at 640x480 (57 x 43 degree field of view), as
  calibrated for the Kinect v1 depth camera (Khoshelham & Elberink 2012, Sensors 12(2)).
- Range: 0.5-4 m; outside it the sensor returns 0 (no reading).
- Axial noise sigma_z(z) = 0.0012 + 0.0019 (z - 0.4)^2 m, lateral noise about 0.8 px
  (Nguyen, Izadi & Lovell 2012, "Modeling Kinect sensor noise for improved 3D
  reconstruction and tracking", 3DIMPVT).
- Quantisation: depth comes from disparity d = f b / z with the 7.5 cm projector-camera
  baseline b, resolved to 1/8 pixel (Khoshelham & Elberink 2012).
- Shadow: where the projector's ray to a surface is blocked by a nearer surface, there is no
  pattern and no reading (tested in disparity space: a pixel s columns toward the projector
  whose disparity is more than s larger occludes it).
"""

from __future__ import annotations

import dataclasses

import numpy as np

WIDTH, HEIGHT = 640, 480


@dataclasses.dataclass(frozen=True)
class KinectModel:
    """Depth camera parameters. Lengths in metres, focal lengths and centre in pixels."""

    fx: float = 580.0
    fy: float = 580.0
    cx: float = 319.5
    cy: float = 239.5
    width: int = WIDTH
    height: int = HEIGHT
    min_range: float = 0.5
    max_range: float = 4.0
    baseline: float = 0.075
    subpixel: float = 1.0 / 8.0
    lateral_px: float = 0.8

    def sigma_z(self, z: np.ndarray) -> np.ndarray:
        """Axial noise standard deviation (m) at depth z (m), Nguyen et al. 2012."""
        return 0.0012 + 0.0019 * (z - 0.4) ** 2

    @property
    def fov_deg(self) -> tuple[float, float]:
        return (
            float(np.degrees(2 * np.arctan(self.width / (2 * self.fx)))),
            float(np.degrees(2 * np.arctan(self.height / (2 * self.fy)))),
        )

    def apply(
        self, depth: np.ndarray, rng: np.random.Generator, jitter: np.ndarray | None = None
    ) -> np.ndarray:
        """Ideal depth (m, float, HxW) -> the Kinect's reading in uint16 millimetres (0 = none).

        Order: lateral jitter (resample each pixel from a neighbour about 0.8 px away), the
        projector's shadow, axial noise, disparity quantisation, range limits. ``jitter``: a
        flat index map from ``jitter_map`` to reuse (drawing one costs more than the rest).
        """
        if jitter is None:
            jitter = self.jitter_map(rng, depth.shape)
        z = depth.astype(np.float32).ravel()[jitter].reshape(depth.shape)
        valid = np.isfinite(z) & (z > 0)
        z = np.where(valid, z, np.float32(1.0))
        fb = np.float32(self.fx * self.baseline)
        disparity = np.where(valid, fb / z, np.float32(0.0))
        valid &= ~self._shadow(disparity)
        z = z + rng.standard_normal(z.shape, dtype=np.float32) * self.sigma_z(z)
        d = np.round(fb / np.maximum(z, 1e-3) / self.subpixel) * np.float32(self.subpixel)
        z = fb / np.maximum(d, np.float32(1e-9))
        valid &= (z >= self.min_range) & (z <= self.max_range)
        return np.where(valid, np.round(z * 1000.0), 0).astype(np.uint16)

    def jitter_map(self, rng: np.random.Generator, shape: tuple[int, int]) -> np.ndarray:
        """Flat indices that move each pixel by rounded N(0, lateral_px) rows and columns."""
        h, w = shape
        jitter = rng.standard_normal((2, h, w), dtype=np.float32) * self.lateral_px
        rows = np.clip(np.arange(h)[:, None] + np.rint(jitter[0]).astype(np.int32), 0, h - 1)
        cols = np.clip(np.arange(w)[None, :] + np.rint(jitter[1]).astype(np.int32), 0, w - 1)
        return (rows * w + cols).ravel().astype(np.int32)  # 1.2 MB a map, not 2.5

    def _shadow(self, disparity: np.ndarray) -> np.ndarray:
        """Pixels the projector (on the side of smaller columns) cannot light.

        Column u is occluded when some u - s has disparity larger by more than s, i.e. when
        d + u somewhere to its left exceeds d(u) + u: one running maximum per row.
        """
        key = disparity + np.arange(disparity.shape[1], dtype=np.float32)[None, :]
        left = np.maximum.accumulate(key, axis=1)
        shadow = np.zeros(disparity.shape, dtype=bool)
        shadow[:, 1:] = left[:, :-1] > key[:, 1:] + 1e-6
        return shadow

    def projection(self, near: float, far: float) -> list[float]:
        """OpenGL projection matrix (column-major, 16 values) matching the intrinsics."""
        w, h = self.width, self.height
        m = np.zeros((4, 4))
        m[0, 0] = 2 * self.fx / w
        m[1, 1] = 2 * self.fy / h
        m[0, 2] = 1 - 2 * self.cx / w
        m[1, 2] = 2 * self.cy / h - 1
        m[2, 2] = -(far + near) / (far - near)
        m[2, 3] = -2 * far * near / (far - near)
        m[3, 2] = -1
        return m.T.reshape(-1).tolist()


# Where the Kinect stands by default (m, robot frame): across the table from the robot,
# above it, looking at the workspace.
EYE = (-1.0, 0.0, 0.45)
TARGET = (-0.3, 0.0, -0.05)


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """4x4 pose of the camera's optical frame (x right, y down, z forward) in the robot
    frame, for a camera at ``eye`` looking at ``target`` (m)."""
    eye, target, up = (np.asarray(v, dtype=float) for v in (eye, target, up))
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, y, z, eye
    return pose


def view_matrix(pose: np.ndarray) -> list[float]:
    """OpenGL view matrix (column-major) of a camera whose optical frame has ``pose``."""
    flip = np.diag([1.0, -1.0, -1.0, 1.0])  # optical (y down, z forward) -> OpenGL (y up, z back)
    view = flip @ np.linalg.inv(pose)
    return view.T.reshape(-1).tolist()
