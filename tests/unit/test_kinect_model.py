"""The Kinect v1 noise model on a flat board: bias, spread, quantisation, range, shadow."""

from __future__ import annotations

import numpy as np
import pytest

from services.kinect.model import KinectModel, look_at, view_matrix

MODEL = KinectModel()


@pytest.mark.parametrize("z", [1.0, 2.0])
def test_flat_board_statistics_match_the_model(z):
    rng = np.random.default_rng(0)
    ideal = np.full((MODEL.height, MODEL.width), z)
    frames = np.stack([MODEL.apply(ideal, rng) for _ in range(4)]).astype(float) / 1000.0
    readings = frames[frames > 0]
    assert readings.size > 0.99 * frames.size  # a flat board has no shadow
    assert abs(readings.mean() - z) < 0.003  # mean error within 3 mm
    sigma = MODEL.sigma_z(z)
    assert abs(readings.std() - sigma) < 0.2 * sigma  # spread within 20 % of sigma(z)


def test_depth_is_quantised_through_disparity():
    ramp = 2.0 + np.linspace(0.0, 0.05, 64).reshape(8, 8)  # 5 cm of depths around 2 m
    quiet = KinectModel(lateral_px=0.0)
    values = np.unique(quiet.apply(ramp, np.random.default_rng(1)))
    step = 2.0**2 * quiet.subpixel / (quiet.fx * quiet.baseline)  # dz = z^2 dd / (f b)
    assert step == pytest.approx(0.0115, abs=5e-4)
    gaps = np.diff(np.sort(values)) / 1000.0
    assert np.all(gaps > 0.5 * step)  # readings sit on the disparity grid, ~1.1 cm apart at 2 m


@pytest.mark.parametrize("z", [0.3, 0.45, 4.5, np.inf])
def test_out_of_range_returns_zero(z):
    ideal = np.full((MODEL.height, MODEL.width), z)
    assert not MODEL.apply(ideal, np.random.default_rng(0)).any()


def test_a_near_edge_casts_a_projector_shadow_on_the_far_side():
    ideal = np.full((20, 200), 2.0)
    ideal[:, 50:100] = 1.0  # a box 1 m in front of a wall at 2 m
    depth = KinectModel(lateral_px=0.0).apply(ideal, np.random.default_rng(0))
    width = MODEL.fx * MODEL.baseline * (1 / 1.0 - 1 / 2.0)  # about 21.75 px
    shadow = np.flatnonzero(depth[10] == 0)
    assert shadow.min() == 100 and abs(len(shadow) - width) <= 1
    assert depth[10, :50].all() and depth[10, 50:100].all()


def test_intrinsics_give_the_kinect_field_of_view():
    h, v = MODEL.fov_deg
    assert h == pytest.approx(57.8, abs=1.0) and v == pytest.approx(45.0, abs=2.5)


def test_projection_and_view_put_a_point_on_its_pixel():
    pose = look_at((-1.0, 0.0, 0.45), (-0.3, 0.0, -0.05))
    point = np.array([-0.3, 0.1, -0.02, 1.0])
    view = np.array(view_matrix(pose)).reshape(4, 4).T
    proj = np.array(MODEL.projection(0.1, 6.0)).reshape(4, 4).T
    clip = proj @ view @ point
    ndc = clip[:3] / clip[3]
    u = (ndc[0] + 1) / 2 * MODEL.width
    v = (1 - ndc[1]) / 2 * MODEL.height
    cam = np.linalg.inv(pose) @ point
    assert u == pytest.approx(MODEL.fx * cam[0] / cam[2] + MODEL.cx + 0.5, abs=0.6)
    assert v == pytest.approx(MODEL.fy * cam[1] / cam[2] + MODEL.cy + 0.5, abs=0.6)
