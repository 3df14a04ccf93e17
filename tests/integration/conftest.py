"""Fixtures of the integration tests that need a whole worker stack."""

from __future__ import annotations

import os

import pytest

from tests.procs import REPO


def start_worker_stack(start_service, router, data, **affordance_env):
    """One worker (simulator, Kinect, calibration, perception) and the affordance service
    that keeps the store in ``data``: the environment for ``afford collect``, the store's
    path, and the simulator's and the affordance service's processes."""
    env = {"AFFORD_DATA_DIR": data}
    sim = start_service("services.simulator", "simulator", timeout=60)
    start_service("services.kinect", "kinect", timeout=60, AFFORD_RATE_HZ=5)
    start_service("services.calibration", "calibration", timeout=60, **env)
    start_service("services.perception", "perception", timeout=60)
    affordance = start_service(
        "services.affordance", "affordance", timeout=60, **env, **affordance_env
    )  # keeps the store
    full_env = dict(os.environ, PYTHONPATH=str(REPO), AFFORD_DATA_DIR=str(data), **router.env)
    return full_env, data / "experience.sqlite", sim, affordance


@pytest.fixture
def stack(start_service, router, tmp_path):
    env, path, sim, _ = start_worker_stack(start_service, router, tmp_path)
    return env, path, sim
