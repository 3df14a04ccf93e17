"""The object feature vector of thesis 3.1.4, and its layout (a name per slot).

Surface features, each a 20-bin histogram (fractions of the object's points) plus min, max,
mean, std and var: normal azimuth (rad, [-pi, pi]), normal zenith (rad, [0, pi]), minimum and
maximum principal curvature (1/m, [-60, 60]) and shape index ([-1, 1]). Then the box pose
(x, y, z in m, theta in rad), the box dimensions (x, y, z in m) and presence (1 seen, 0 not;
a vanished object has all else 0).

Curvatures: a quadric z = a u^2 + b u v + c v^2 + d u + e v + f is fitted by least squares
to each point's neighbours in its tangent frame (the normal as z); the principal curvatures
are the eigenvalues of [[2a, b], [b, 2c]] (the shape operator at the point; Goldfeather &
Interrante 2004, "A novel cubic-order algorithm for approximating principal direction
vectors", ACM TOG; here the quadric, second-order variant). Shape index
SI = (2/pi) arctan((k_max + k_min) / (k_max - k_min)) (Koenderink & van Doorn 1992): +1 a
dome, 0 a saddle, -1 a cup; a point whose curvatures are both below FLAT is a plane: 0.
Signs: normals point out of the object (toward the camera), so a convex surface has
positive curvature.
"""

from __future__ import annotations

import numpy as np

BINS = 20
RANGES = {
    "azimuth": (-np.pi, np.pi),
    "zenith": (0.0, np.pi),
    "curv_min": (-60.0, 60.0),
    "curv_max": (-60.0, 60.0),
    "shape_index": (-1.0, 1.0),
}
STATS = ("min", "max", "mean", "std", "var")
#: |curvature| (1/m) below which a point counts as flat: a radius of curvature over 12.5 cm,
#: above the noise a Kinect's 1-2 mm depth noise leaves in a 2-3 cm neighbourhood.
FLAT = 8.0


def layout() -> list[str]:
    """Names of the feature slots, in order (133 of them)."""
    names = []
    for surface in RANGES:
        names += [f"{surface}_hist_{i:02d}" for i in range(BINS)]
        names += [f"{surface}_{s}" for s in STATS]
    names += ["pos_x", "pos_y", "pos_z", "theta", "dim_x", "dim_y", "dim_z", "presence"]
    return names


LAYOUT = layout()
SIZE = len(LAYOUT)


def curvatures(points: np.ndarray, normals: np.ndarray, neighbours: np.ndarray):
    """Principal curvatures (k_min, k_max; 1/m) from a quadric fit, at M sample points.

    points: N x 3; neighbours: M x (k+1) indices into points, each row starting with the
    sample point itself (a KD-tree query of the samples against all points does that);
    normals: M x 3, unit, outward, at the sample points.
    """
    n = len(neighbours)
    centres = points[neighbours[:, 0]]
    z_axis = normals
    helper = np.where(np.abs(z_axis[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    u_axis = np.cross(z_axis, helper)
    u_axis /= np.linalg.norm(u_axis, axis=1, keepdims=True)
    v_axis = np.cross(z_axis, u_axis)
    rel = points[neighbours] - centres[:, None, :]  # M x k x 3
    local = rel @ np.stack([u_axis, v_axis, z_axis], axis=-1)  # N x k x 3: (u, v, h)
    u, v, h = local[..., 0], local[..., 1], local[..., 2]
    design = np.stack([u * u, u * v, v * v, u, v, np.ones_like(u)], axis=-1)  # N x k x 6
    design_t = design.transpose(0, 2, 1)
    gram = design_t @ design + 1e-9 * np.eye(6)
    coef = np.linalg.solve(gram, design_t @ h[..., None])[..., 0]
    a, b, c = coef[:, 0], coef[:, 1], coef[:, 2]
    # a height h along the outward normal that falls away from the point is convex: -2a
    shape = -np.stack([np.stack([2 * a, b], -1), np.stack([b, 2 * c], -1)], -2)
    eig = np.linalg.eigvalsh(shape.reshape(n, 2, 2))
    return eig[:, 0], eig[:, 1]


def shape_index(k_min: np.ndarray, k_max: np.ndarray) -> np.ndarray:
    """Koenderink's shape index in [-1, 1]; 0 where the surface is (nearly) flat."""
    diff = k_max - k_min
    si = (2 / np.pi) * np.arctan2(k_max + k_min, diff)
    flat = (np.abs(k_max) < FLAT) & (np.abs(k_min) < FLAT)
    return np.where(flat, 0.0, np.clip(si, -1.0, 1.0))


def surface_block(values: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """20-bin histogram (fractions) plus min, max, mean, std, var of one surface feature."""
    hist, _ = np.histogram(np.clip(values, lo, hi), bins=BINS, range=(lo, hi))
    hist = hist / max(1, len(values))
    stats = [values.min(), values.max(), values.mean(), values.std(), values.var()]
    return np.concatenate([hist, stats])


def feature_vector(points, normals, neighbours, box) -> np.ndarray:
    """The feature vector (LAYOUT order) of one object seen now.

    points: the object's N x 3 points; neighbours and normals: at M sample points (see
    ``curvatures``); box: (x, y, z, theta, dim_x, dim_y, dim_z) in the robot frame (m, rad).
    """
    azimuth = np.arctan2(normals[:, 1], normals[:, 0])
    zenith = np.arccos(np.clip(normals[:, 2], -1.0, 1.0))
    k_min, k_max = curvatures(points, normals, neighbours)
    si = shape_index(k_min, k_max)
    blocks = [
        surface_block(values, *RANGES[name])
        for name, values in zip(RANGES, (azimuth, zenith, k_min, k_max, si), strict=True)
    ]
    return np.concatenate(blocks + [np.asarray(box, dtype=float), [1.0]])


def absent() -> np.ndarray:
    """The feature vector of an object that is no longer seen: presence 0, all else 0."""
    return np.zeros(SIZE)
