"""From one depth frame to objects with oriented boxes and feature vectors (thesis 3.1.4).

depth + intrinsics -> point cloud (camera frame) -> robot frame (the calibration transform)
-> workspace crop -> 8 mm voxel grid -> table plane by a seeded RANSAC, removed -> clusters
of the points above it (DBSCAN) -> clusters larger than a hand-or-arm threshold dropped ->
per object: an oriented box (the footprint's smallest rectangle; a ball's or an upright
round object's centre from its shape), normals, curvatures, the feature vector.
Geometry in ``services.perception.geometry`` (voxels, DBSCAN, normals: numpy and scipy's
KD-tree); the table's RANSAC in numpy (repeatable frame by frame).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from scipy.spatial import ConvexHull, QhullError, cKDTree

from core.features import feature_vector
from services.common.transform import Pinhole
from services.perception.geometry import dbscan, pca_normals, voxel_down_sample
from services.perception.segment import STANDS, split_touching


@dataclasses.dataclass(frozen=True)
class PipelineSettings:
    """Workspace crop (m, robot frame), voxel size, RANSAC and DBSCAN parameters, the width
    and height above which a cluster is a hand or arm rather than an object, and the
    normal/curvature neighbourhood size."""

    x: tuple[float, float] = (-0.70, -0.07)  # the robot's chest is at -0.045
    y: tuple[float, float] = (-0.45, 0.45)
    z: tuple[float, float] = (-0.15, 0.40)
    voxel: float = 0.008
    plane_distance: float = 0.008
    above_plane: float = 0.012
    cluster_eps: float = 0.025
    cluster_min_points: int = 8
    max_extent: float = 0.30
    max_height: float = 0.26  # the tallest object is 0.22 m; an arm reaching in is taller
    neighbours: int = 24
    samples: int = 200  # surface features at up to this many points per object
    pixel_stride: int = 2  # every 2nd row and column: 3-4 mm apart at 1 m, finer than the voxels
    seed: int = 0  # the table's RANSAC: the same frame gives the same objects
    split: bool = True  # clusters cut where free space lies between their points (segment.py)


@dataclasses.dataclass
class Detection:
    """One object in one frame: its box (x, y, z, theta, dim_x, dim_y, dim_z) and features."""

    box: np.ndarray
    features: np.ndarray
    points: int


def cloud(
    depth_mm: np.ndarray,
    intrinsics: Pinhole,
    camera_to_robot: np.ndarray,
    stride: int = 1,
    crop: PipelineSettings | None = None,
) -> np.ndarray:
    """Valid depth pixels (every ``stride``-th row and column) as N x 3 points in the robot
    frame (m); only those inside ``crop``'s workspace box when given. Column by column
    (numpy's N x 3 products and reductions are several times slower)."""
    sub = depth_mm[::stride, ::stride]
    rows, cols = np.nonzero(sub)
    z = sub[rows, cols] / 1000.0
    k = intrinsics
    x = (cols * stride - k.cx) * z / k.fx
    y = (rows * stride - k.cy) * z / k.fy
    r, t = camera_to_robot[:3, :3], camera_to_robot[:3, 3]
    out = [r[a, 0] * x + r[a, 1] * y + r[a, 2] * z + t[a] for a in range(3)]
    if crop is not None:
        keep = np.ones(len(z), dtype=bool)
        for column, (lo, hi) in zip(out, (crop.x, crop.y, crop.z), strict=True):
            keep &= (column >= lo) & (column <= hi)
        out = [column[keep] for column in out]
    return np.stack(out, axis=1)


def table_plane(
    points: np.ndarray, distance: float, iterations: int, seed: int
) -> tuple[float, float, float, float]:
    """The dominant plane (a, b, c, d; unit normal, ax + by + cz + d = 0): RANSAC over
    ``iterations`` random point triples (Fischler & Bolles 1981), all scored at once on
    600 random points, then a least-squares fit (SVD) to the winner's inliers within
    ``distance`` m among all the points.

    Not open3d's segment_plane: its parallel RANSAC gave planes that differed by ~1e-5 m
    between runs on the same frame, and a replayed recording must give the live output.
    """
    rng = np.random.default_rng(seed)
    p0, p1, p2 = (points[i] for i in rng.integers(0, len(points), size=(3, iterations)))
    normals = np.cross(p1 - p0, p2 - p0)
    length = np.linalg.norm(normals, axis=1)
    keep = length > 1e-12
    normals = normals[keep] / length[keep, None]
    offsets = -np.sum(normals * p0[keep], axis=1)
    scored = points[rng.integers(0, len(points), size=min(len(points), 600))]
    votes = (np.abs(scored @ normals.T + offsets) < distance).sum(axis=0)
    winner = int(np.argmax(votes))
    best = np.abs(points @ normals[winner] + offsets[winner]) < distance
    centre = points[best].mean(axis=0)
    normal = np.linalg.svd(points[best] - centre, full_matrices=False)[2][2]
    return (*normal.tolist(), float(-normal @ centre))


def oriented_box(points: np.ndarray, table_z: float) -> np.ndarray:
    """(x, y, z, theta, dim_x, dim_y, dim_z): the footprint's orientation theta (rad, in
    [-pi/2, pi/2)), visible extents along its axes (dim_x along theta; from the 0.5th to
    the 99.5th percentile, so that a few noisy edge points do not widen it), height from
    ``table_z`` (the table's height under it, or the foot of an object resting on another).

    theta: the orientation of the smallest rectangle around the footprint's convex hull
    (rotating calipers; Freeman & Shapira 1975), turned to the footprint's principal axis
    (PCA) so that dim_x is the longer side. PCA alone, as in the thesis, fails on what a
    camera sees of a box: two faces, an L-shaped footprint whose principal axis is diagonal.
    """
    xy = points[:, :2]
    centre = xy.mean(axis=0)
    _, vecs = np.linalg.eigh(np.cov((xy - centre).T))
    major = float(np.arctan2(vecs[1, 1], vecs[0, 1]))
    theta = _min_area_angle(xy, major)
    if abs(np.cos(theta - major)) < abs(np.sin(theta - major)):
        theta += np.pi / 2  # of the rectangle's two axes, take the one nearer the major axis
    theta = (theta + np.pi / 2) % np.pi - np.pi / 2
    rot = np.array([[np.cos(theta), np.sin(theta)], [-np.sin(theta), np.cos(theta)]])
    local = (xy - centre) @ rot.T
    lo, hi = np.percentile(local, [0.5, 99.5], axis=0)  # a few noisy edge points ignored
    mid = centre + ((lo + hi) / 2) @ rot
    height = float(points[:, 2].max() - table_z)
    return np.array([mid[0], mid[1], table_z + height / 2, theta, *(hi - lo), height])


def _min_area_angle(xy: np.ndarray, fallback: float) -> float:
    try:
        hull = xy[ConvexHull(xy).vertices]
    except QhullError:
        return fallback
    edges = np.diff(np.vstack([hull, hull[:1]]), axis=0)
    angles = np.arctan2(edges[:, 1], edges[:, 0]) % (np.pi / 2)
    u, v = _turned(hull, angles)  # the hull turned by each edge's angle at once
    area = np.ptp(u, axis=0) * np.ptp(v, axis=0)
    return float(angles[int(np.argmin(area))]) if len(angles) else fallback


def attach_fragments(
    points: np.ndarray,
    labels: np.ndarray,
    small: int = 40,
    reach: float = 0.04,
    below: float = 0.01,
) -> np.ndarray:
    """Give a small cluster to the nearest large one when they come within ``reach`` m (a
    cup's handle cut off by the projector's shadow), or within ``below`` m of it seen from
    above (a strip of a box's side face at a grazing angle, split from the faces above it);
    other labels unchanged."""
    labels = labels.copy()
    ids, counts = np.unique(labels[labels >= 0], return_counts=True)
    big = ids[counts >= small]
    if len(big) == 0:
        return labels
    big_mask = np.isin(labels, big)
    tree, footprint = cKDTree(points[big_mask]), cKDTree(points[big_mask, :2])
    owners = labels[big_mask]
    for label in ids[counts < small]:
        member = labels == label
        distance, index = tree.query(points[member])
        flat, flat_index = footprint.query(points[member, :2])
        if distance.min() < reach:
            labels[member] = owners[index[distance.argmin()]]
        elif flat.min() < below:
            labels[member] = owners[flat_index[flat.argmin()]]
    return labels


def fit_sphere(points: np.ndarray, normals: np.ndarray) -> np.ndarray | None:
    """(cx, cy, cz, r) when the points lie on a sphere, else None: within 2 mm + 5 % of r,
    the surface normals point away from the centre (mean angle under 20 degrees; a box's
    few flat faces can fit a sphere's distance test, never its normals), and the points
    span at least r in height (a ball shows most of its height; the flat top of a low box
    fits a wide, shallow cap whose normals all point up).

    The sphere by algebraic least squares (``_kasa``).
    """
    fit = _kasa(points)
    if fit is None:
        return None
    centre, radius = fit
    residual = np.sqrt(np.mean((np.linalg.norm(points - centre, axis=1) - radius) ** 2))
    if radius > 0.15 or residual > 0.002 + 0.05 * radius:
        return None
    if np.ptp(points[:, 2]) < radius:
        return None
    radial = (points - centre) / np.linalg.norm(points - centre, axis=1, keepdims=True)
    if np.mean(np.sum(radial * normals, axis=1)) < np.cos(np.radians(20)):
        return None
    return np.array([*centre, radius])


def fit_upright_cylinder(points: np.ndarray, normals: np.ndarray) -> np.ndarray | None:
    """(cx, cy, r) of an upright round object (a cylinder or a cup), else None.

    A circle fitted to the footprint of the wall points (normals within 60 degrees of
    horizontal), by algebraic least squares (Kasa 1976) refitted on the points within
    3 mm + 3 % of r until they stay the same, so that a mug's handle drops out. Accepted when
    the inliers are 70 % or more of at least 30 wall points, their normals are radial up to
    sign (mean angle under 25 degrees; a cup's inner far wall faces the axis), and the
    circle explains the footprint better than a rectangle does: the rms distance to the
    circle under 0.45 times the rms distance to the sides of the best-fitting rectangle.
    The two faces a camera sees of a box fit an arc roughly, a rectangle's corner exactly:
    over the catalogue (benchmarks/bench_perception_accuracy.py) that ratio was 0.50 or
    more for boxes, 0.44 or less for cylinders and cups.
    Why: the box of what the camera sees of a cylinder is its near half, and a mug's
    includes its handle; the axis is where the object is.
    """
    wall = np.abs(normals[:, 2]) < np.sin(np.radians(60))
    if wall.sum() < 30:
        return None
    xy, nxy = points[wall, :2], normals[wall, :2]
    inlier = np.ones(len(xy), dtype=bool)
    for _ in range(12):  # until the inliers stay the same
        if inlier.sum() < 12:
            return None
        fit = _kasa(xy[inlier])
        if fit is None:
            return None
        centre, radius = fit
        distance = np.linalg.norm(xy - centre, axis=1)
        previous, inlier = inlier, np.abs(distance - radius) < 0.003 + 0.03 * radius
        if np.array_equal(inlier, previous):
            break
    if radius > 0.15 or inlier.mean() < 0.7:
        return None
    radial = (xy[inlier] - centre) / distance[inlier, None]
    n = nxy[inlier] / np.maximum(np.linalg.norm(nxy[inlier], axis=1, keepdims=True), 1e-9)
    if np.mean(np.abs(np.sum(radial * n, axis=1))) < np.cos(np.radians(25)):
        return None
    circle_rms = np.sqrt(np.mean((distance[inlier] - radius) ** 2))
    if circle_rms >= 0.45 * _rectangle_rms(xy[inlier]):
        return None
    return np.array([*centre, radius])


def _turned(xy: np.ndarray, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Footprint coordinates along the axes at each angle: (points, angles) arrays u, v."""
    c, s = np.cos(angles), np.sin(angles)
    return xy[:, :1] * c + xy[:, 1:] * s, -xy[:, :1] * s + xy[:, 1:] * c


def _kasa(points: np.ndarray) -> tuple[np.ndarray, float] | None:
    """Centre and radius of the circle (2-D) or sphere (3-D) through ``points`` by
    algebraic least squares (Kasa 1976): |p|^2 = 2 c.p + (r^2 - |c|^2) is linear in c and
    the constant; None when the fit has no real radius."""
    design = np.c_[2 * points, np.ones(len(points))]
    sol, *_ = np.linalg.lstsq(design, (points**2).sum(axis=1), rcond=None)
    centre = sol[:-1]
    radius2 = sol[-1] + centre @ centre
    return (centre, float(np.sqrt(radius2))) if radius2 > 0 else None


def _rectangle_rms(xy: np.ndarray) -> float:
    """The rms distance of footprint points to the nearest side of their bounding rectangle,
    at the orientation (1 degree steps) where it is least. (The smallest-area rectangle
    will not do: an L of two faces has a triangular hull, whose smallest rectangles tie.)"""
    u, v = _turned(xy, np.radians(np.arange(90)))
    to_side = np.minimum.reduce([u - u.min(0), u.max(0) - u, v - v.min(0), v.max(0) - v])
    return float(np.sqrt((to_side**2).mean(axis=0)).min())


def detect(
    depth_mm: np.ndarray,
    intrinsics: Pinhole,
    camera_to_robot: np.ndarray,
    settings: PipelineSettings,
) -> tuple[list[Detection], dict[str, float]]:
    """Objects in one frame, and the time each stage took (ms)."""
    times: dict[str, float] = {}
    t = time.perf_counter()

    def lap(name: str) -> None:
        nonlocal t
        now = time.perf_counter()
        times[name] = times.get(name, 0.0) + 1e3 * (now - t)
        t = now

    s = settings
    pts = voxel_down_sample(
        cloud(depth_mm, intrinsics, camera_to_robot, s.pixel_stride, s), s.voxel
    )
    lap("cloud")
    if len(pts) < 3 * s.cluster_min_points:
        return [], times
    a, b, c, d = table_plane(pts, s.plane_distance, 100, s.seed)
    if c < 0:
        a, b, c, d = -a, -b, -c, -d
    height = (pts @ np.array([a, b, c]) + d) / np.linalg.norm([a, b, c])
    above = pts[height > s.above_plane]
    lap("plane")
    if len(above) < s.cluster_min_points:
        return [], times
    labels = dbscan(above, s.cluster_eps, s.cluster_min_points)
    if s.split:
        lift = height[height > s.above_plane]
        labels = split_touching(
            above, lift, labels, s.cluster_eps, depth_mm, intrinsics, camera_to_robot
        )
    labels = attach_fragments(above, labels)
    lap("clusters")
    camera = camera_to_robot[:3, 3]
    found = []
    for label in range(labels.max() + 1 if labels.size else 0):
        member = above[labels == label]
        if len(member) < s.cluster_min_points:
            continue  # a speck, or a label that attach_fragments emptied
        extent = member.max(axis=0) - member.min(axis=0)
        table_z = float(-(a * member[:, 0].mean() + b * member[:, 1].mean() + d) / c)
        if extent.max() > s.max_extent or member[:, 2].max() - table_z > s.max_height:
            continue  # a hand or arm in view (wide or reaching high above the table)
        k = min(s.neighbours, len(member) - 1)
        tree = cKDTree(member)
        normal = pca_normals(member, k, camera, tree)
        lap("normals")
        samples = np.linspace(0, len(member) - 1, min(len(member), s.samples)).astype(int)
        _, neighbours = tree.query(member[samples], k=k + 1)
        floor = float(member[:, 2].min())  # an object resting on another: from its own foot
        box = oriented_box(member, table_z if floor - table_z < STANDS else floor)
        sphere = fit_sphere(member, normal)
        if sphere is not None:  # a ball shows only its near half: take the sphere's centre
            box[[0, 1, 2]] = sphere[:3]
            box[[4, 5]] = 2 * sphere[3]
        elif (upright := fit_upright_cylinder(member, normal)) is not None:
            box[[0, 1]] = upright[:2]
            box[[4, 5]] = 2 * upright[2]
        features = feature_vector(member, normal[samples], neighbours, box)
        lap("features")
        found.append(Detection(box=box, features=features, points=len(member)))
    return found, times
