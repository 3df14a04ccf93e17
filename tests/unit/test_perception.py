"""Perception's geometry on small real data: curvature, shape index, boxes, tracking."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from bus_schema.errors import BadRequest
from services.perception.features import (
    LAYOUT,
    RANGES,
    SIZE,
    curvatures,
    feature_vector,
    shape_index,
)
from services.perception.pipeline import Settings, detect, oriented_box
from services.perception.service import depth_array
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
    with pytest.raises(BadRequest) as info:
        depth_array({"depth": {"dtype": "uint16", "shape": [10, 10], "data": b"\0" * 200}})
    assert info.value.field == "depth"
    empty = np.zeros((480, 640), np.uint16)
    intr = {"fx": 580.0, "fy": 580.0, "cx": 319.5, "cy": 239.5}
    found, _ = detect(empty, intr, np.eye(4), Settings())
    assert found == []
