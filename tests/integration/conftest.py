"""Fixtures of the integration tests that need a whole worker stack."""

from __future__ import annotations

import os

import pytest

from tests.procs import REPO


@pytest.fixture
def stack(start_service, router, tmp_path):
    env = {"AFFORD_DATA_DIR": tmp_path}
    sim = start_service("services.simulator", "simulator", timeout=60)
    start_service("services.kinect", "kinect", timeout=60, AFFORD_RATE_HZ=5)
    start_service("services.calibration", "calibration", timeout=60, **env)
    start_service("services.perception", "perception", timeout=60)
    start_service("services.affordance", "affordance", timeout=60, **env)  # keeps the store
    full_env = dict(os.environ, PYTHONPATH=str(REPO), AFFORD_DATA_DIR=str(tmp_path), **router.env)
    return full_env, tmp_path / "experience.sqlite", sim
