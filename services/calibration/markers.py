"""Finding the LED markers, where the robot's kinematics puts them, and the rigid fit.

- Detection: each marker has its own saturated colour; its pixels are those whose channels
  are high where the colour is 1 and low where it is 0. The centroid pixel and the median
  depth of its pixels give the sphere's front surface; the centre is one radius further
  along the viewing ray.
- Forward kinematics: the robot's own model (the URDF, ``core.urdf``), posed with the joint
  angles the robot reports.
- Fit: the rotation by Kabsch's method (the SVD of the centred points' cross-covariance,
  its sign fixed so it is a rotation), the translation from the centroids (Umeyama 1991
  without scale), refitted once without correspondences whose residual exceeds 3 times
  the RMS.
"""

from __future__ import annotations

import numpy as np

from core.urdf import Urdf
from services.common.transform import Pinhole

HIGH, LOW = 120, 70  # channel thresholds (0-255) for a marker's colour
MIN_PIXELS = 12


def detect(
    rgb: np.ndarray,
    depth_mm: np.ndarray,
    colors: dict[str, tuple],
    intrinsics: Pinhole,
    radius: float,
) -> dict[str, np.ndarray]:
    """Camera-frame centres (m) of the markers seen in one registered RGB + depth frame.

    intrinsics: the Kinect's (its info port's CameraInfo)."""
    found = {}
    channels = [rgb[..., i].astype(np.int16) for i in range(3)]
    for name, color in colors.items():
        mask = np.ones(depth_mm.shape, dtype=bool)
        for channel, on in zip(channels, color, strict=True):
            mask &= channel > HIGH if on > 0.5 else channel < LOW
        mask &= depth_mm > 0
        rows, cols = np.nonzero(mask)
        if rows.size < MIN_PIXELS:
            continue
        z = np.median(depth_mm[rows, cols]) / 1000.0
        u, v = cols.mean(), rows.mean()
        k = intrinsics
        surface = np.array([(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z])
        found[name] = surface + radius * surface / np.linalg.norm(surface)
    return found


class MarkerKinematics:
    """The robot's body schema: where each marker is for given joint angles."""

    def __init__(self, urdf: str, markers: list[str]):
        self.urdf = Urdf(urdf)
        links = {j.name: j.child for j in self.urdf.joints}
        self.marker_links = {m: links[f"{m}_fixed"] for m in markers}

    def markers(self, joints: dict[str, float]) -> dict[str, np.ndarray]:
        poses = self.urdf.link_poses(joints)
        return {m: poses[link][:3, 3].copy() for m, link in self.marker_links.items()}

    def close(self) -> None:
        """Nothing to release."""


def fit(camera: np.ndarray, robot: np.ndarray) -> tuple[np.ndarray, float]:
    """Rigid transform T (4x4) with robot ~ T camera for N x 3 point pairs; and the RMS (m)."""
    if len(camera) < 3:
        raise ValueError(f"a rigid fit needs 3 or more markers, got {len(camera)}")
    mc, mr = camera.mean(axis=0), robot.mean(axis=0)
    u, _, vt = np.linalg.svd((camera - mc).T @ (robot - mr))
    flip = np.diag([1.0, 1.0, np.sign(np.linalg.det(vt.T @ u.T))])  # a rotation, not a mirror
    rotation = vt.T @ flip @ u.T
    transform = np.eye(4)
    transform[:3, :3] = rotation
    transform[:3, 3] = mr - rotation @ mc
    residuals = robot - (camera @ transform[:3, :3].T + transform[:3, 3])
    return transform, float(np.sqrt(np.mean(np.sum(residuals**2, axis=1))))


def robust_fit(camera: np.ndarray, robot: np.ndarray) -> tuple[np.ndarray, float, int]:
    """``fit``, then once more without pairs whose residual is over 3 x RMS; (T, rms, rejected)."""
    transform, rms = fit(camera, robot)
    residuals = np.linalg.norm(robot - (camera @ transform[:3, :3].T + transform[:3, 3]), axis=1)
    keep = residuals <= max(3 * rms, 1e-4)
    if keep.sum() >= 3 and not keep.all():
        transform, rms = fit(camera[keep], robot[keep])
    return transform, rms, int((~keep).sum())
