"""Touching objects told apart: a cluster cut where the camera sees free space between its
points (issue 43, item 0).

DBSCAN joins every two objects closer than its reach, so two objects that touch come out
as one cluster. What separates them in a depth frame is the crease where their surfaces
meet: a valley (two cylinders side by side), a step (a cup beside a taller box), a corner
(an object standing on a box's top). A chord between two points on either side of such a
crease runs through the air in front of the crease, so the camera sees the surface behind
the chord's midpoint: the frame's depth at the midpoint's pixel is farther than the
midpoint. On one convex object the chord runs inside it (the surface is in front), and on
a flat face along it. So the cluster's neighbour links (the pairs within DBSCAN's reach)
are dropped where the depth behind the midpoint exceeds ``FREE`` and the rest are joined
(connected components). A piece smaller than ``SMALL`` points goes back to the piece it
shares the most links with, so the split only stands where every part is an object's
worth of points.

Why depth alone, not the Kinect's colour: the catalogue has 9 colours for 35 objects, so
touching neighbours share a colour about one time in nine, and the frame the pipeline gets
is the depth stream (colour would double each frame's transfer). Why not the tracks' last
boxes: a scene seen for the first time (every placement of the experiment) has none.

Thresholds, from the sensor and the catalogue (fixed before any accuracy was looked at):
``FREE`` is 8 mm, above the Kinect model's depth noise at the table (about 3 mm at 1 m, with
disparity steps of 2-3 mm) and above the sagitta of a 2.5 cm chord on the most curved
concave surface an object shows the camera (a cup's inner wall of 3 cm radius: 2.7 mm). A
link whose midpoint falls on a pixel with no depth (the projector's shadow, which a tall
object casts on its neighbour) carries no evidence of a joining surface and is dropped too.
``HOLLOW`` is 0: a piece whose surface is on balance concave toward the camera is the inside
of a bowl or a mug (every object shows the camera a convex or flat outside); on the
development scenes the pieces' mean bends were -0.19 and -0.13 (insides) and 0.055 or more
(outsides); -0.1 had left a wide mug's inner wall (-0.085 to -0.099) cut off in the
conformance suite. ``SMALL`` is ``attach_fragments``' size of a fragment (40 points). The
pieces a cut leaves are then checked against what an object is: ``LOW`` and ``NARROW`` from
the catalogue's smallest (4 cm high, 4 cm across), ``STANDS``/``RESTS`` from the voxel size.
``SHARE`` (a crease whose links across are under 15 % cut is noise) was set on the
development scenes (bench_scenes.py seed 0 and bench_perception_accuracy.py's single
objects): the cuts between touching objects there had 32-100 % of their crossing links cut,
the two that split a lone object 7 and 11 %; scene seed 1 is held out and measured.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from services.common.transform import Pinhole
from services.perception.geometry import pca_normals

FREE = 0.008  # m of free space behind a link's midpoint that cuts the link, at the least
BEND = 0.2  # ... and at least this share of the link's length (a crease bent by 44 degrees)
SMALL = 40  # points: a smaller piece is part of the piece beside it
ALONG = (0.5,)  # where along a link the camera's view is read
OVER = 2  # cut links over a point that make it a crease point
HOLLOW = 0.0  # a piece whose mean bend is below this (net concave): the inside of a cup
NEIGHBOURS = 24  # the pipeline's normal neighbourhood
NARROW = 0.02  # m: a narrower piece is a strip of a face or a handle
SHARE = 0.15  # of the links between two pieces: fewer of them cut is noise, not a crease
LOW = 0.03  # m above the table: a lower piece is too low to judge its cut by
STANDS = 0.025  # m above the table: a piece whose lowest point is lower stands on it
RESTS = 0.015  # m: a piece resting on another rises this far above its top
CREASE = 0.01  # m: a point this near a cut link's midpoint lies on the crease


def free_behind(
    a: np.ndarray,
    b: np.ndarray,
    depth_mm: np.ndarray,
    intrinsics: Pinhole,
    camera_to_robot: np.ndarray,
) -> np.ndarray:
    """For links a[i] - b[i] (robot frame, m): how far (m, along the camera's axis) the
    surface the frame shows lies behind the link, the most of its points at a quarter,
    half and three quarters of its length; +inf where one of them falls on a pixel with
    no depth or outside the frame."""
    r, t = camera_to_robot[:3, :3], camera_to_robot[:3, 3]
    h, w = depth_mm.shape
    k = intrinsics
    out = np.full(len(a), -np.inf)
    for share in ALONG:
        p = (a + share * (b - a) - t) @ r  # camera frame: r's transpose applied to each row
        z = p[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.rint(k.fx * p[:, 0] / z + k.cx)
            v = np.rint(k.fy * p[:, 1] / z + k.cy)
        inside = (z > 0) & (u >= 0) & (u < w) & (v >= 0) & (v < h)
        seen = depth_mm[v[inside].astype(np.int64), u[inside].astype(np.int64)] / 1000.0
        free = np.full(len(a), np.inf)
        free[inside] = np.where(seen > 0, seen - z[inside], np.inf)
        out = np.maximum(out, free)
    return out


def split_touching(
    points: np.ndarray,
    height: np.ndarray,
    labels: np.ndarray,
    eps: float,
    depth_mm: np.ndarray,
    intrinsics: Pinhole,
    camera_to_robot: np.ndarray,
) -> np.ndarray:
    """``labels`` (DBSCAN's, -1 noise) with each cluster cut along its creases into the
    objects that touch in it (see the module's doc); a cluster that does not come apart
    into pieces of ``SMALL`` points or more keeps its label. New clusters are numbered
    after the existing ones."""
    labels = labels.copy()
    following = int(labels.max()) + 1 if labels.size else 0
    for label in range(following):
        member = np.flatnonzero(labels == label)
        if len(member) < 2 * SMALL:
            continue
        pieces = _pieces(points[member], height[member], eps, depth_mm, intrinsics,
                         camera_to_robot)  # fmt: skip
        for piece in range(1, int(pieces.max()) + 1):
            labels[member[pieces == piece]] = following
            following += 1
    return labels


def _pieces(points, height, eps, depth_mm, intrinsics, camera_to_robot) -> np.ndarray:
    """0, 1, ... per piece of one cluster's points (all 0 when it stays whole): its links
    within ``eps`` cut where free space lies behind them, the points under a cut link
    (the crease) set apart, the rest joined by the links left and each crease point given
    to the piece of its nearest point. Two pieces few of whose links between them are
    cut are joined again (``_join_weak``); then merged into the piece they share the most
    links with: pieces under ``SMALL`` points, pieces too low or too narrow to be an object
    (``_low``, ``_narrow``), pieces that float (``_floating``), pieces hollow toward the
    camera (``_hollow``)."""
    n = len(points)
    tree = cKDTree(points)
    pairs = tree.query_pairs(eps, output_type="ndarray")
    if len(pairs) == 0:
        return np.zeros(n, dtype=np.int64)
    a, b = points[pairs[:, 0]], points[pairs[:, 1]]
    free = free_behind(a, b, depth_mm, intrinsics, camera_to_robot)
    joined = free <= np.maximum(FREE, BEND * np.linalg.norm(a - b, axis=1))
    if joined.all():
        return np.zeros(n, dtype=np.int64)
    middles = cKDTree((a[~joined] + b[~joined]) / 2)
    crease = middles.query_ball_point(points, CREASE, return_length=True) >= OVER
    if crease.all() or not crease.any():
        return np.zeros(n, dtype=np.int64)
    kept = pairs[joined & ~crease[pairs[:, 0]] & ~crease[pairs[:, 1]]]
    graph = coo_matrix((np.ones(len(kept)), (kept[:, 0], kept[:, 1])), shape=(n, n))
    count, piece = connected_components(graph, directed=False)
    core = np.flatnonzero(~crease)
    _, nearest = cKDTree(points[core]).query(points[crease])
    piece[crease] = piece[core[nearest]]
    piece = _merge(piece, pairs, np.bincount(piece, minlength=count) < SMALL)
    piece = _join_weak(piece, pairs, joined)
    if piece.max() > 0:
        piece = _merge(piece, pairs, _low(piece, height) | _narrow(piece, points))
    if piece.max() > 0:
        piece = _merge(piece, pairs, _floating(piece, points, height))
    if piece.max() > 0:
        normal = pca_normals(points, min(NEIGHBOURS, n - 1), camera_to_robot[:3, 3], tree)
        piece = _merge(piece, pairs, _hollow(piece, pairs, points, normal))
    return piece


def _low(piece, height) -> np.ndarray:
    """Per piece: whether its top is under ``LOW`` above the table: less than two 8 mm
    voxels above what the table's removal leaves (1.2 cm), so the cut between it and the
    rest has a voxel or two of its face to be judged by. An L-shaped hook (two 2 cm bars)
    is cut at its inner corner otherwise; the lowest of the thesis's objects is 4 cm."""
    return np.array([height[piece == k].max() < LOW for k in range(piece.max() + 1)])


def _narrow(piece, points) -> np.ndarray:
    """Per piece: whether its footprint is under ``NARROW`` across (the 5th to 95th
    percentile along its minor axis): a strip of a face seen at a grazing angle, or a mug's
    handle, not an object (the narrowest of the thesis's is 4 cm across)."""
    out = np.zeros(piece.max() + 1, dtype=bool)
    for k in range(len(out)):
        xy = points[piece == k, :2] - points[piece == k, :2].mean(axis=0)
        minor = np.linalg.eigh(xy.T @ xy)[1][:, 0]
        lo, hi = np.percentile(xy @ minor, [5, 95])
        out[k] = hi - lo < NARROW
    return out


def _join_weak(piece, pairs, joined) -> np.ndarray:
    """Two pieces joined again, the weakest first, while fewer than ``SHARE`` of the links
    between them are cut: the crease between two objects is seen along its length, so most
    links across it run through air; a few noisy depths over one object's face cut a few
    of its links, and the crease they leave is crossed by many whole ones."""
    while piece.max() > 0:
        a, b = piece[pairs[:, 0]], piece[pairs[:, 1]]
        across = a != b
        lo, hi = np.minimum(a, b)[across], np.maximum(a, b)[across]
        key = lo * (piece.max() + 1) + hi
        keys, where, links = np.unique(key, return_inverse=True, return_counts=True)
        cut = np.bincount(where, weights=~joined[across], minlength=len(keys))
        weakest = int(np.argmin(cut / links))
        if cut[weakest] >= SHARE * links[weakest]:
            break
        first, second = divmod(int(keys[weakest]), piece.max() + 1)
        piece = np.unique(np.where(piece == second, first, piece), return_inverse=True)[1]
    return piece


def _floating(piece, points, height) -> np.ndarray:
    """Per piece: whether it neither stands on the table (its lowest point within
    ``STANDS`` of it) nor rests on another piece (it starts above that piece's bottom and
    below its top, rises ``RESTS`` above its top, its centre over its footprint): a
    mug's handle, a strip of a box's top face."""
    count = piece.max() + 1
    low = np.array([height[piece == k].min() for k in range(count)])
    top = np.array([height[piece == k].max() for k in range(count)])
    lo = np.array([points[piece == k, :2].min(axis=0) for k in range(count)])
    hi = np.array([points[piece == k, :2].max(axis=0) for k in range(count)])
    centre = (lo + hi) / 2
    out = low > STANDS
    for k in np.flatnonzero(out):
        under = (
            (low[k] > low + RESTS)
            & (low[k] < top)
            & (top[k] > top + RESTS)
            & np.all((centre[k] >= lo) & (centre[k] <= hi), axis=1)
        )
        out[k] = not under.any()
    return out


def _hollow(piece, pairs, points, normal) -> np.ndarray:
    """Per piece: whether its surface is hollow toward the camera (the mean over its own
    links of (n_i - n_j) . (p_i - p_j) / |p_i - p_j|: positive on a convex surface, about
    0 on a flat one, negative on the inside of a cup)."""
    i, j = pairs[:, 0], pairs[:, 1]
    own = piece[i] == piece[j]
    d = points[i[own]] - points[j[own]]
    bend = np.einsum("ij,ij->i", normal[i[own]] - normal[j[own]], d) / np.linalg.norm(d, axis=1)
    count = np.bincount(piece[i[own]], minlength=piece.max() + 1)
    total = np.bincount(piece[i[own]], weights=bend, minlength=piece.max() + 1)
    return total < HOLLOW * np.maximum(count, 1)


def _merge(piece, pairs, gone: np.ndarray) -> np.ndarray:
    """Pieces marked ``gone`` merged, one at a time, into the piece they share the most
    links with; renumbered 0, 1, ... (all 0 when one piece is left)."""
    piece = piece.copy()
    sizes = np.bincount(piece, minlength=len(gone))
    gone = gone & (sizes > 0)
    while gone.any() and (sizes > 0).sum() > 1:
        small = int(np.flatnonzero(gone)[0])
        a, b = piece[pairs[:, 0]], piece[pairs[:, 1]]
        touching = np.r_[b[a == small], a[b == small]]
        touching = touching[touching != small]
        into = int(np.bincount(touching).argmax()) if touching.size else int(sizes.argmax())
        piece[piece == small] = into
        sizes[into] += sizes[small]
        sizes[small] = 0
        gone[small] = False
    _, renumbered = np.unique(piece, return_inverse=True)
    return renumbered
