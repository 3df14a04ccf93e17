"""The gymnasium environment's bus backend on the real worker services (simulator,
Kinect, calibration, perception): the checker passes, and the same seed gives the same
episode (perception's seeded snapshots), as the in-process backend does."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from afford.experiment.gym import AffordanceEnv
from bus_schema.sim import BEHAVIORS
from core.features import LAYOUT
from services.common.client import call

pytestmark = [pytest.mark.timeout(600), pytest.mark.filterwarnings("ignore::UserWarning")]


def test_the_bus_backend_passes_the_checker_and_repeats_an_episode(stack, bus, router):
    env = AffordanceEnv("bus", router=router.endpoint, objects=["box-cube", "cylinder-can"])
    try:
        check_env(env, skip_close_check=True)
        runs = []
        for _ in range(2):
            obs, info = env.reset(seed=4)
            steps = [(obs, info["object"], info["placement"], "", None)]
            for behavior in ("push-left", "pull"):
                obs, _, terminated, truncated, info = env.step(BEHAVIORS.index(behavior))
                steps.append((obs, info["object"], info["placement"], info["label"], info))
                if terminated or truncated:
                    break
            runs.append(steps)
        first, again = runs
        assert len(first) == len(again) >= 2
        for a, b in zip(first, again, strict=True):
            assert np.array_equal(a[0], b[0]), "the same seed, other features"
            assert a[1:4] == b[1:4]
            if a[4] is not None:
                assert np.array_equal(a[4]["samples"], b[4]["samples"])
        assert first[0][0][-1] == 1.0 and first[0][0].shape == (len(LAYOUT),)
        # the episode's object is the one the simulator holds, where perception saw it
        objects = call(bus, "icub/sim/rpc", {"op": "objects"})["objects"]
        assert [o["name"] for o in objects] == [first[0][1]]
    finally:
        env.close()
