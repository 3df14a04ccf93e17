"""Perception's geometry on small real data: curvature, shape index, boxes, tracking."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from bus_schema.arrays import NDArray
from bus_schema.errors import BadRequest
from bus_schema.vision import CameraInfo, DepthFrame
from core.features import (
    LAYOUT,
    RANGES,
    SIZE,
    curvatures,
    feature_vector,
    shape_index,
)
from services.common.bus import make_header
from services.perception.frames import depth_array
from services.perception.pipeline import (
    PipelineSettings,
    attach_fragments,
    detect,
    fit_sphere,
    fit_upright_cylinder,
    oriented_box,
)
from services.perception.tracker import Tracker


def sphere(radius: float, n: int = 600, seed: int = 0):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    v = v[v[:, 0] < 0.2]  # the half a camera on the -x side sees
    return v * radius, v  # points, outward normals


def plane(n: int = 400, seed: int = 0):
    rng = np.random.default_rng(seed)
    pts = np.c_[rng.uniform(-0.04, 0.04, (n, 2)), np.zeros(n)]
    return pts, np.tile([0.0, 0.0, 1.0], (n, 1))


def neighbours(points, k=24):
    return cKDTree(points).query(points, k=k + 1)[1]


def test_curvature_of_a_sphere_is_one_over_its_radius_and_a_plane_is_flat():
    pts, nrm = sphere(0.05)
    k_min, k_max = curvatures(pts, nrm, neighbours(pts))
    assert np.median(k_min) == pytest.approx(20.0, rel=0.1)
    assert np.median(k_max) == pytest.approx(20.0, rel=0.1)
    pts, nrm = plane()
    k_min, k_max = curvatures(pts, nrm, neighbours(pts))
    assert np.abs(np.median(k_max)) < 0.5 and np.abs(np.median(k_min)) < 0.5


def test_shape_index_histograms_of_a_ball_and_a_box_peak_where_the_geometry_says():
    si = LAYOUT.index("shape_index_hist_00")
    box = (0.0, 0.0, 0.0, 0.0, 0.08, 0.08, 0.08)
    ball = feature_vector(*sphere(0.05), neighbours(sphere(0.05)[0]), box)[si : si + 20]
    pts, nrm = plane()
    flat = feature_vector(pts, nrm, neighbours(pts), box)[si : si + 20]
    dome, middle = slice(15, 20), slice(9, 11)  # SI in [0.5, 1] vs SI near 0
    assert ball[dome].sum() > 0.8 and flat[middle].sum() > 0.8
    assert ball.argmax() >= 17 and flat.argmax() in (9, 10)


def test_shape_index_values():
    assert shape_index(np.array([20.0]), np.array([20.0]))[0] == pytest.approx(1.0)  # dome
    assert shape_index(np.array([-20.0]), np.array([-20.0]))[0] == pytest.approx(-1.0)  # cup
    assert shape_index(np.array([0.0]), np.array([20.0]))[0] == pytest.approx(0.5)  # ridge
    assert shape_index(np.array([-20.0]), np.array([20.0]))[0] == pytest.approx(0.0)  # saddle


def test_layout_names_every_slot_once():
    assert len(LAYOUT) == len(set(LAYOUT)) == SIZE == 5 * 25 + 8
    assert LAYOUT[-8:] == [
        "pos_x",
        "pos_y",
        "pos_z",
        "theta",
        "dim_x",
        "dim_y",
        "dim_z",
        "presence",
    ]
    assert list(RANGES) == ["azimuth", "zenith", "curv_min", "curv_max", "shape_index"]


def test_oriented_box_recovers_a_rotated_footprint():
    rng = np.random.default_rng(0)
    local = np.c_[
        rng.uniform(-0.06, 0.06, 2000), rng.uniform(-0.02, 0.02, 2000), rng.uniform(0, 0.05, 2000)
    ]
    yaw = 0.5
    rot = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    pts = local @ rot.T + [-0.3, 0.1, -0.05]
    x, y, z, theta, dx, dy, dz = oriented_box(pts, table_z=-0.05)
    assert (x, y) == pytest.approx((-0.3, 0.1), abs=0.002)
    assert theta == pytest.approx(yaw, abs=0.02)
    assert (dx, dy, dz) == pytest.approx((0.12, 0.04, 0.05), abs=0.003)
    assert z == pytest.approx(-0.025, abs=0.002)


def test_tracker_keeps_ids_through_motion_and_reports_the_vanished():
    tracker = Tracker()
    cube = np.array([-0.3, 0.1, -0.015, 0.0, 0.07, 0.07, 0.07])
    ball = np.array([-0.3, -0.2, 0.01, 0.0, 0.12, 0.08, 0.12])
    ids, absent = tracker.update([cube, ball])
    assert ids == {0: 1, 1: 2} and absent == []
    pushed = cube + [0.0, -0.2, 0, 0, 0, 0, 0]  # 20 cm left, no overlap left
    ids, absent = tracker.update([pushed])
    assert ids == {0: 1} and absent == [2]  # the ball is gone, the cube kept its id
    ids, _ = tracker.update([pushed, np.array([-0.5, 0.3, 0.0, 0.0, 0.03, 0.03, 0.2])])
    assert ids == {0: 1, 1: 3}


def test_bad_frames_are_refused_or_empty():
    small = NDArray(dtype="uint16", shape=[10, 10], data=b"\0" * 200)
    intr = CameraInfo(fx=580.0, fy=580.0, cx=319.5, cy=239.5, width=640, height=480)
    with pytest.raises(BadRequest) as info:
        depth_array(DepthFrame(header=make_header(DepthFrame, 0, "test"), depth=small, info=intr))
    assert info.value.field == "depth.shape"
    empty = np.zeros((480, 640), np.uint16)
    found, _ = detect(empty, intr, np.eye(4), PipelineSettings())
    assert found == []


def upright_cylinder(centre, radius, height, n=500, seed=0, handle=False):
    """The half of an upright cylinder's wall facing a camera on the -x side, as points and
    outward normals; with ``handle``, a 2.7 cm handle on the +y side (a mug turned so that
    the camera sees it edge-on)."""
    rng = np.random.default_rng(seed)
    angle = rng.uniform(np.pi / 2, 3 * np.pi / 2, n)
    z = rng.uniform(0, height, n)
    normals = np.c_[np.cos(angle), np.sin(angle), np.zeros(n)]
    points = np.c_[centre[0] + radius * normals[:, 0], centre[1] + radius * normals[:, 1], z]
    if handle:
        m = n // 4
        hz = rng.uniform(height / 4, 3 * height / 4, m)
        hy = centre[1] + radius + rng.uniform(0.0, 0.027, m)
        points = np.r_[points, np.c_[np.full(m, centre[0] - 0.006), hy, hz]]
        normals = np.r_[normals, np.tile([-1.0, 0.0, 0.0], (m, 1))]
    return points + rng.normal(0, 0.0005, points.shape), normals


CLUSTERS = np.load(Path(__file__).parents[1] / "fixtures" / "perception_clusters.npz")


def cluster(name: str):
    """A real cluster (points, normals, truth) from tests/fixtures/perception_clusters.npz."""
    parts = ("points", "normals", "truth")
    return tuple(CLUSTERS[f"{name}_{part}"].astype(float) for part in parts)


def test_a_cylinder_fit_finds_the_axis_of_what_the_camera_sees_of_a_mug():
    points, normals = upright_cylinder((-0.3, 0.1), 0.033, 0.08, handle=True)
    fit = fit_upright_cylinder(points, normals)
    assert fit is not None
    assert fit[:2] == pytest.approx((-0.3, 0.1), abs=0.001)  # the handle does not pull it
    assert fit[2] == pytest.approx(0.033, abs=0.001)
    # the box of the same points is pulled toward the camera and the handle
    box = oriented_box(points, table_z=0.0)
    assert np.hypot(box[0] + 0.3, box[1] - 0.1) > 0.01


@pytest.mark.parametrize("name", ["cup-mug-small_4_noisy", "cylinder-can_0_noisy"])
def test_round_objects_seen_by_the_kinect_fit_their_axis(name):
    points, normals, truth = cluster(name)
    fit = fit_upright_cylinder(points, normals)
    assert fit is not None
    assert np.hypot(*(fit[:2] - truth[:2])) < 0.004
    assert 2 * fit[2] == pytest.approx(truth[3], abs=0.006)
    assert fit_sphere(points, normals) is None


@pytest.mark.parametrize("name", ["box-flat_4_ideal", "box-cube_10_ideal", "box-tall-thin_3_noisy"])
def test_boxes_seen_by_the_kinect_are_neither_cylinders_nor_balls(name):
    points, normals, _ = cluster(name)
    assert fit_upright_cylinder(points, normals) is None
    assert fit_sphere(points, normals) is None


def test_a_ball_seen_by_the_kinect_fits_its_sphere():
    points, normals, truth = cluster("ball-tennis_0_noisy")
    fit = fit_sphere(points, normals)
    assert fit is not None
    assert fit[:3] == pytest.approx(truth[:3], abs=0.003)
    assert 2 * fit[3] == pytest.approx(truth[3], abs=0.005)


def test_a_strip_of_a_face_below_an_object_is_attached_to_it():
    rng = np.random.default_rng(0)
    body = np.c_[rng.uniform(-0.38, -0.30, 300), rng.uniform(0.025, 0.085, 300), np.full(300, 0.11)]
    strip = np.c_[np.linspace(-0.31, -0.303, 8), np.full(8, 0.024), np.linspace(-0.03, 0.016, 8)]
    far = np.c_[np.full(8, -0.15), np.linspace(-0.2, -0.19, 8), np.zeros(8)]  # another object
    points = np.r_[body, strip, far]
    labels = np.r_[np.zeros(300, int), np.ones(8, int), np.full(8, 2)]
    out = attach_fragments(points, labels)
    assert (out[300:308] == 0).all()  # 9 cm below the top face, within 1 cm of it from above
    assert (out[308:] == 2).all()
