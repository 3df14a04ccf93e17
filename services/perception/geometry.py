"""Point-cloud geometry of the pipeline, on numpy and scipy's KD-tree: voxel down-sampling,
DBSCAN clustering and PCA normals.

The same definitions as open3d's ``voxel_down_sample``, ``cluster_dbscan`` and
``estimate_normals`` with a k-nearest search (Rusu 2009: the normal is the covariance's
least eigenvector), which the pipeline used before: open3d added ~105 MB to every
perception process for these three calls. What differs is order, not geometry: voxels come
out sorted by their grid index, and clusters are numbered by their first core point in that
order; a border point within reach of two clusters joins the one of its nearest core point.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree


def voxel_down_sample(points: np.ndarray, voxel: float) -> np.ndarray:
    """The mean point of each occupied cell of a ``voxel`` m grid (N x 3 -> M x 3), the
    grid's origin half a cell below the points' lowest corner (open3d's)."""
    if len(points) == 0:
        return points.reshape(0, 3)
    # column by column: numpy's axis-0 reductions over N x 3 arrays are ~20x slower
    cols = [points[:, a] for a in range(3)]
    cells = [np.floor((c - (c.min() - 0.5 * voxel)) / voxel).astype(np.int64) for c in cols]
    span = [int(c.max()) + 1 for c in cells]
    keys = (cells[0] * span[1] + cells[1]) * span[2] + cells[2]  # one integer a cell
    total = span[0] * span[1] * span[2]
    if total <= 8 * len(points) + 1_000_000:  # a dense count: no sort
        counts = np.bincount(keys, minlength=total)
        occupied = np.flatnonzero(counts > 0)
        sums = [np.bincount(keys, weights=c, minlength=total)[occupied] for c in cols]
        return np.stack(sums, axis=1) / counts[occupied, None]
    _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    sums = [np.bincount(inverse, weights=c) for c in cols]
    return np.stack(sums, axis=1) / counts[:, None]


def dbscan(points: np.ndarray, eps: float, min_points: int) -> np.ndarray:
    """DBSCAN labels (Ester et al. 1996): 0, 1, ... per cluster, -1 for noise. A point with
    at least ``min_points`` points (itself included) within ``eps`` m is a core point;
    core points within ``eps`` of each other share a cluster; a point that is not a core
    point joins the cluster of its nearest core point within ``eps``, if any."""
    n = len(points)
    labels = np.full(n, -1, dtype=np.int64)
    if n == 0:
        return labels
    tree = cKDTree(points)
    pairs = tree.query_pairs(eps, output_type="ndarray")
    counts = np.bincount(pairs.ravel(), minlength=n) + 1
    core = counts >= min_points
    if not core.any():
        return labels
    linked = pairs[core[pairs[:, 0]] & core[pairs[:, 1]]]
    graph = coo_matrix((np.ones(len(linked)), (linked[:, 0], linked[:, 1])), shape=(n, n))
    _, component = connected_components(graph, directed=False)
    members = np.flatnonzero(core)
    _, first = np.unique(component[members], return_index=True)
    order = np.empty(component.max() + 1, dtype=np.int64)
    order[component[members[np.sort(first)]]] = np.arange(len(first))  # by first core point
    labels[core] = order[component[core]]
    border = np.flatnonzero(~core & (counts > 1))
    if border.size:
        core_tree = cKDTree(points[members])
        distance, nearest = core_tree.query(points[border], distance_upper_bound=eps)
        found = np.isfinite(distance)
        labels[border[found]] = labels[members[nearest[found]]]
    return labels


def pca_normals(points: np.ndarray, k: int, camera: np.ndarray, tree=None) -> np.ndarray:
    """Unit normals (N x 3): the least eigenvector of the covariance of each point's ``k``
    nearest points (itself included), turned to face ``camera`` (a position, m). ``tree``:
    a ``cKDTree`` of ``points`` already built."""
    _, idx = (tree if tree is not None else cKDTree(points)).query(points, k=k)
    near = points[idx]  # N x k x 3
    centred = near - near.mean(axis=1, keepdims=True)
    cov = np.einsum("nki,nkj->nij", centred, centred) / k
    _, vectors = np.linalg.eigh(cov)
    out = vectors[:, :, 0]
    flip = np.einsum("ij,ij->i", out, camera - points) < 0
    out[flip] *= -1.0
    return out
