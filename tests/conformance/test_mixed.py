"""Engines side by side: one worker on pybullet and one on MuJoCo serve one run, the run
keeps each worker's engine and every interaction the engine that carried it out."""

from __future__ import annotations

import os

import pytest

from services.affordance.store import ExperienceStore
from tests.integration.experiment import collect
from tests.procs import REPO

pytestmark = pytest.mark.timeout(600)


def test_one_run_on_two_engines_records_each_interactions_engine(start_service, router, tmp_path):
    for instance, engine in (("w1", "pybullet"), ("w2", "mujoco")):
        start_service("services.simulator", "simulator", instance=instance, timeout=60,
                      AFFORD_ENGINE=engine)  # fmt: skip
        start_service("services.kinect", "kinect", instance=instance, timeout=60,
                      AFFORD_RATE_HZ=5)  # fmt: skip
        start_service("services.calibration", "calibration", instance=instance, timeout=60,
                      AFFORD_DATA_DIR=tmp_path)  # fmt: skip
        start_service("services.perception", "perception", instance=instance, timeout=60)
    start_service("services.affordance", "affordance", timeout=60, AFFORD_DATA_DIR=tmp_path)
    env = dict(os.environ, PYTHONPATH=str(REPO), AFFORD_DATA_DIR=str(tmp_path), **router.env)
    refused = collect(env, "--run", "one", "--engine", "mujoco", wait=False)
    _, err = refused.communicate(timeout=300)
    assert refused.returncode == 2 and "--engine mujoco, but worker(s) {'w1': 'pybullet'}" in err
    collect(env, "--run", "mixed")
    store = ExperienceStore(tmp_path / "experience.sqlite")
    try:
        assert store.info("mixed")["config"]["engines"] == {"w1": "pybullet", "w2": "mujoco"}
        engines = [item.truth.engine for item in store.interactions("mixed")]
    finally:
        store.close()
    assert len(engines) == 6 and set(engines) == {"pybullet", "mujoco"}
