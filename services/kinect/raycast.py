"""Depth and colour by casting the camera's rays on the CPU: no GL context, no GPU.

Every pixel's ray is intersected in closed form with each primitive of the scene (box:
the slab test, Kay & Kajiya 1986; sphere and cylinder: the quadratic of the ray and the
surface, the cylinder's caps as planes; a mesh: Moller & Trumbore 1997 per triangle), in
the primitive's own frame, only for the pixels inside the primitive's projected bounding
box. The ray through pixel (u, v) is the intrinsics' own, ((u - cx) / fx, (v - cy) / fy,
1) in the optical frame (x right, y down, z forward), so the ray parameter of a hit is its
depth along the optical axis, and a pixel's ray is separable: a column term plus a row
term, which lets every test run on whole rectangles of pixels at once.

The nearest hit along each ray gives the depth. The colour is computed only when asked
(``Hits.rgb``): the hit primitive's colour, shaded by the cosine between its surface
normal and the ray (a light at the camera). Surfaces are analytic where a GL renderer
tessellates cylinders and spheres (``benchmarks/bench_kinect.py`` compares the two).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from services.kinect.model import KinectModel

AMBIENT = 0.35  # share of a surface's colour lit whatever its angle to the camera
MESH_CHUNK = 2048  # rays per block when testing a mesh's triangles (memory ~ rays x triangles)
BACKGROUND = (0.78, 0.82, 0.86)  # what a ray that hits nothing shows (a pale wall)


@dataclasses.dataclass(frozen=True)
class Shape:
    """One primitive, in its own frame (centred on its origin).

    kind: box | sphere | cylinder (axis z) | mesh; dims: box half extents (3), sphere
    (radius,), cylinder (radius, half length); triangles: a mesh's T x 3 x 3 vertices (m,
    scaled); color: RGB in [0, 1]."""

    kind: str
    dims: tuple[float, ...]
    color: tuple[float, float, float]
    triangles: np.ndarray | None = None

    def corners(self) -> np.ndarray:
        """8 x 3 corners of the shape's bounding box in its own frame."""
        if self.kind == "mesh":
            flat = self.triangles.reshape(-1, 3)
            lo, hi = flat.min(axis=0), flat.max(axis=0)
        else:
            if self.kind == "box":
                half = np.asarray(self.dims, dtype=float)
            elif self.kind == "sphere":
                half = np.full(3, self.dims[0])
            else:
                half = np.array([self.dims[0], self.dims[0], self.dims[1]])
            lo, hi = -half, half
        return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                         for z in (lo[2], hi[2])])  # fmt: skip


@dataclasses.dataclass
class _Cast:
    """One shape's test: its pixel rectangle, the camera centre and the rotation taking
    optical-frame rays into the shape's frame."""

    shape: Shape
    rect: tuple[int, int, int, int]  # rows r0:r1, columns c0:c1
    origin: np.ndarray  # 3, shape frame
    rotation: np.ndarray  # 3 x 3: shape-frame ray = rotation.T @ optical-frame ray
    triangle: np.ndarray | None = None  # a mesh's: which triangle each ray of rect hit


class Hits:
    """What the rays hit: the depth (m along the optical axis, inf for none) and, per
    pixel, which shape; ``rgb()`` shades them (computed once, when first asked)."""

    def __init__(self, caster: Raycaster, depth: np.ndarray, index: np.ndarray, casts: list):
        self.caster, self.depth, self.index, self.casts = caster, depth, index, casts
        self._rgb: np.ndarray | None = None

    def rgb(self) -> np.ndarray:
        """HxWx3 uint8: each shape's colour times (AMBIENT + (1 - AMBIENT) cos)."""
        if self._rgb is None:
            self._rgb = self._shade()
        return self._rgb

    def _shade(self) -> np.ndarray:
        c = self.caster
        level = np.full(self.depth.shape, 255, dtype=np.uint8)  # AMBIENT + (1 - AMBIENT) cos
        for k, cast in enumerate(self.casts):
            r0, r1, c0, c1 = cast.rect
            mine = self.index[r0:r1, c0:c1] == k
            if not mine.any():
                continue
            d = c.directions(cast.rotation, cast.rect)
            t = np.where(mine, self.depth[r0:r1, c0:c1], 0)
            point = [np.float32(cast.origin[a]) + t * d[a] for a in range(3)]
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                cos = _facing(cast, point, d) / np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
            lit = AMBIENT + (1.0 - AMBIENT) * np.clip(np.nan_to_num(cos), 0.0, 1.0)
            np.copyto(level[r0:r1, c0:c1], np.rint(255 * lit).astype(np.uint8), where=mine)
        colors = np.array([k.shape.color for k in self.casts] + [BACKGROUND], dtype=np.float32)
        lut = np.rint(colors[:, None, :] * np.arange(256, dtype=np.float32)[None, :, None])
        lut[-1] = np.rint(255 * colors[-1])  # the background is not shaded
        return lut.astype(np.uint8)[self.index, level]


class Raycaster:
    """Renders lists of posed shapes for one camera model (``KinectModel``)."""

    def __init__(self, model: KinectModel, offset: float = 0.0):
        """``offset``: where in a pixel its ray passes (0: at (u, v) itself, as the
        intrinsics say; 0.5: at its centre, as a GL renderer samples)."""
        self.model = model
        self.u = ((np.arange(model.width) + offset - model.cx) / model.fx).astype(np.float32)
        self.v = ((np.arange(model.height) + offset - model.cy) / model.fy).astype(np.float32)

    def directions(self, rot: np.ndarray, rect: tuple) -> list[np.ndarray]:
        """The three components (each rows x columns) of the rays of the pixel rectangle
        ``rect`` in the frame that ``rot`` (optical frame from it) turns to the optical one."""
        r0, r1, c0, c1 = rect
        return [
            (rot[0, a] * self.u[c0:c1])[None, :] + (rot[1, a] * self.v[r0:r1] + rot[2, a])[:, None]
            for a in range(3)
        ]  # fmt: skip

    def cast(
        self,
        camera: np.ndarray,
        shapes: list[tuple[Shape, np.ndarray]],
        near: float = 0.1,
        behind: Hits | None = None,
    ) -> Hits:
        """What a camera whose optical frame has the 4x4 pose ``camera`` (robot frame)
        sees of ``shapes``: (shape, its 4x4 pose) each; in front of ``behind``, what the
        same camera saw of other shapes (the still scenery, cast once), when given."""
        m = self.model
        if behind is None:
            depth = np.full((m.height, m.width), np.inf, dtype=np.float32)
            index = np.full((m.height, m.width), -1, dtype=np.int32)  # -1: nothing
            casts = []
        else:
            depth, index, casts = behind.depth.copy(), behind.index.copy(), list(behind.casts)
        to_camera = np.linalg.inv(camera)
        for k, (shape, pose) in enumerate(shapes, start=len(casts)):
            local = to_camera @ pose  # the shape's frame in the optical frame
            rect = self._rect(shape, local, near)
            rot = local[:3, :3]
            cast = _Cast(shape, rect or (0, 0, 0, 0), -(rot.T @ local[:3, 3]), rot)
            casts.append(cast)
            if rect is None:
                continue
            r0, r1, c0, c1 = rect
            d = self.directions(rot, rect)  # the shape-frame rays, one axis at a time
            if shape.kind == "mesh":  # which triangle, kept for the shading
                t, cast.triangle = _mesh_rect(shape.triangles, cast.origin.astype(np.float32), d)
            else:
                t = _intersect(shape, cast.origin.astype(np.float32), d)
            window = depth[r0:r1, c0:c1]  # views: updated in place
            closer = (t < window) & (t > near)
            np.copyto(window, t, where=closer)
            index[r0:r1, c0:c1][closer] = k
        return Hits(self, depth, index, casts)

    def render(
        self, camera: np.ndarray, shapes: list[tuple[Shape, np.ndarray]], near: float = 0.1
    ) -> tuple[np.ndarray, np.ndarray]:
        """RGB (HxWx3 uint8) and depth along the optical axis (HxW float64, m; inf where no
        shape is): ``cast`` and its colour."""
        hits = self.cast(camera, shapes, near)
        return hits.rgb(), hits.depth.astype(np.float64)

    def _rect(self, shape: Shape, local: np.ndarray, near: float) -> tuple | None:
        """Rows and columns (r0, r1, c0, c1) of the image the shape can cover; None when it
        is wholly behind the camera or outside the image."""
        m = self.model
        pts = shape.corners() @ local[:3, :3].T + local[:3, 3]
        z = pts[:, 2]
        if z.max() <= near:
            return None
        if z.min() <= near:  # the box straddles the camera's plane: every pixel may see it
            return 0, m.height, 0, m.width
        u = m.fx * pts[:, 0] / z + m.cx
        v = m.fy * pts[:, 1] / z + m.cy
        c0, c1 = max(0, int(np.floor(u.min())) - 1), min(m.width, int(np.ceil(u.max())) + 2)
        r0, r1 = max(0, int(np.floor(v.min())) - 1), min(m.height, int(np.ceil(v.max())) + 2)
        if c0 >= c1 or r0 >= r1:
            return None
        return r0, r1, c0, c1


def _intersect(shape: Shape, o: np.ndarray, d: list[np.ndarray]) -> np.ndarray:
    """Ray parameter of the first hit in front of the camera (inf for a miss) of the rays
    ``o + t d`` (``d``: the three components, each an array of the rectangle's shape)."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        if shape.kind == "box":
            return _box(shape.dims, o, d)
        if shape.kind == "sphere":
            return _sphere(shape.dims[0], o, d)
        if shape.kind == "cylinder":
            return _cylinder(shape.dims[0], shape.dims[1], o, d)
        if shape.kind == "mesh":
            return _mesh_rect(shape.triangles, o, d)[0]
    raise ValueError(f"no ray test for a {shape.kind!r}")


def _mesh_rect(triangles: np.ndarray, o: np.ndarray, d: list[np.ndarray]) -> tuple:
    """``_mesh`` for a rectangle of rays given by components: (t, triangle), its shape."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t, which = _mesh(triangles, o, np.stack([a.ravel() for a in d], axis=1))
    return t.reshape(d[0].shape), which.reshape(d[0].shape)


def _box(half, o, d) -> np.ndarray:
    near = far = None
    for a in range(3):
        inv = np.float32(1.0) / d[a]
        t1 = (np.float32(-half[a] - o[a])) * inv
        t2 = (np.float32(half[a] - o[a])) * inv
        lo, hi = np.fmin(t1, t2), np.fmax(t1, t2)
        near = lo if near is None else np.fmax(near, lo)
        far = hi if far is None else np.fmin(far, hi)
    t = np.where(near > 0, near, far)
    t[~((far >= near) & (far > 0))] = np.inf
    return t


def _sphere(r, o, d) -> np.ndarray:
    dx, dy, dz = d
    a = dx * dx + dy * dy + dz * dz
    b = np.float32(o[0]) * dx + np.float32(o[1]) * dy + np.float32(o[2]) * dz
    c = np.float32(o @ o - r * r)
    disc = b * b - a * c
    t = (-b - np.sqrt(disc)) / a
    t[~(disc >= 0)] = np.inf
    return t


def _cylinder(r, h, o, d) -> np.ndarray:
    dx, dy, dz = d
    a = dx * dx + dy * dy
    b = np.float32(o[0]) * dx + np.float32(o[1]) * dy
    c = np.float32(o[0] ** 2 + o[1] ** 2 - r * r)
    disc = b * b - a * c
    t = (-b - np.sqrt(disc)) / a
    z = np.float32(o[2]) + t * dz
    t[~((disc >= 0) & (np.abs(z) <= h) & (t > 0))] = np.inf
    # the cap facing the camera (the origin is outside the cylinder's slab, or the ray
    # cannot reach a cap from inside it)
    if abs(o[2]) > h:
        cap_z = h if o[2] > 0 else -h
        cap = np.float32(cap_z - o[2]) / dz
        x, y = np.float32(o[0]) + cap * dx, np.float32(o[1]) + cap * dy
        inside = (x * x + y * y <= np.float32(r * r)) & (cap > 0) & (cap < t)
        np.copyto(t, cap, where=inside)
    return t


def _mesh(triangles: np.ndarray, o: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(t, triangle index) of the first hit of each ray (N x 3 directions)."""
    v0 = triangles[:, 0].astype(np.float32)
    e1 = (triangles[:, 1] - triangles[:, 0]).astype(np.float32)
    e2 = (triangles[:, 2] - triangles[:, 0]).astype(np.float32)
    s = (o - v0).astype(np.float32)  # T x 3: one origin for every ray
    q = np.cross(s, e1)  # T x 3
    t_num = np.einsum("ij,ij->i", e2, q)
    best = np.full(len(d), np.inf, dtype=np.float32)
    which = np.zeros(len(d), dtype=np.int64)
    for start in range(0, len(d), MESH_CHUNK):
        ray = d[start : start + MESH_CHUNK].astype(np.float32)
        p = np.cross(ray[:, None, :], e2[None, :, :])  # N x T x 3
        det = np.einsum("ntk,tk->nt", p, e1)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / det
            u = np.einsum("ntk,tk->nt", p, s) * inv
            v = (ray @ q.T) * inv
            t = t_num[None, :] * inv
        ok = (np.abs(det) > 1e-12) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
        t = np.where(ok, t, np.inf)
        k = t.argmin(axis=1)
        best[start : start + len(ray)] = t[np.arange(len(ray)), k]
        which[start : start + len(ray)] = k
    return best, which


def _facing(cast: _Cast, p: list[np.ndarray], d: list[np.ndarray]) -> np.ndarray:
    """|n . d| at hit points ``p`` of rays ``d`` (components, shape frame), n the unit
    surface normal there."""
    shape = cast.shape
    if shape.kind == "box":  # the face the point lies on: where |p_a| / half_a is largest
        q = [np.abs(p[a]) / np.float32(shape.dims[a]) for a in range(3)]
        first = (q[0] >= q[1]) & (q[0] >= q[2])
        return np.abs(np.where(first, d[0], np.where(q[1] >= q[2], d[1], d[2])))
    if shape.kind == "sphere":
        return np.abs(p[0] * d[0] + p[1] * d[1] + p[2] * d[2]) / np.float32(shape.dims[0])
    if shape.kind == "cylinder":
        r, h = shape.dims
        side = np.abs(p[0] * d[0] + p[1] * d[1]) / np.float32(r)
        return np.where(np.abs(p[2]) >= h - 1e-4, np.abs(d[2]), side)
    rays = np.stack([a.ravel() for a in d], axis=1)
    tri = shape.triangles[cast.triangle.ravel()]  # the triangles the cast found
    face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    face /= np.maximum(np.linalg.norm(face, axis=1, keepdims=True), 1e-12)
    return np.abs(np.einsum("ij,ij->i", face, rays)).reshape(d[0].shape)


def load_obj(path: str, scale: float) -> np.ndarray:
    """The triangles (T x 3 x 3, m) of a Wavefront OBJ file's faces (polygons split into
    fans), scaled by ``scale``."""
    vertices, faces = [], []
    with open(path, encoding="utf-8", errors="replace") as handle:
        for line in handle:
            if line.startswith("v "):
                vertices.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("f "):
                ids = [int(tok.split("/")[0]) for tok in line.split()[1:]]
                ids = [i - 1 if i > 0 else len(vertices) + i for i in ids]
                faces += [(ids[0], ids[j], ids[j + 1]) for j in range(1, len(ids) - 1)]
    if not faces:
        raise ValueError(f"{path}: no faces")
    return np.asarray(vertices, dtype=np.float64)[np.asarray(faces)] * scale
