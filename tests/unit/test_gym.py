"""The gymnasium environment's in-process backend (the bare simulator, the Kinect model
and perception's pipeline in this process): the checker, seeding, the episode's end."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from afford.experiment.gym import AffordanceEnv
from bus_schema.sim import BEHAVIORS
from core.features import LAYOUT

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")  # the checker's advice


@pytest.fixture(scope="module")
def env():
    made = gymnasium.make("afford/Affordance-v0", objects=["box-cube", "ball-tennis"])
    yield made
    made.close()


def episode(env, seed: int, actions: list[int]):
    obs, info = env.reset(seed=seed)
    out = [(obs, info["object"], info["placement"])]
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        out.append((obs, info["label"], info["samples"]))
        if terminated or truncated:
            break
    return out


def test_the_checker_passes(env):
    check_env(env.unwrapped)


def test_the_same_seed_gives_the_same_episode_and_another_seed_another(env):
    first = episode(env, 11, [2, 3])
    again = episode(env, 11, [2, 3])
    assert len(first) == len(again)
    for a, b in zip(first, again, strict=True):
        assert np.array_equal(a[0], b[0]) and a[1] == b[1]
        if isinstance(a[2], np.ndarray):
            assert np.array_equal(a[2], b[2])
    other = [episode(env, seed, [])[0] for seed in range(12, 16)]
    assert any((o[1], o[2]) != first[0][1:] for o in other)  # another object or placement


def test_a_step_reports_what_the_behavior_did(env):
    obs, info = env.reset(seed=5, options={"object": "box-cube"})
    assert info["object"] == "box-cube" and not info["unseen"]
    assert obs.shape == (len(LAYOUT),) and obs[-1] == 1.0  # seen: presence 1
    assert abs(obs[LAYOUT.index("dim_z")] - 0.07) < 0.01  # the cube's 7 cm, as perceived
    obs2, reward, terminated, truncated, info = env.step(BEHAVIORS.index("push-left"))
    assert info["behavior"] == "push-left" and reward == 0.0
    assert info["samples"].shape[1] == 8 and len(info["samples"]) > 10
    if info["label"] == "moved-left":  # perceived further left (negative y: the robot's left)
        assert obs2[LAYOUT.index("pos_y")] < obs[LAYOUT.index("pos_y")] - 0.03
    with pytest.raises(ValueError, match="action must be"):
        env.step(7)


def test_episodes_end_when_the_object_is_gone_or_after_max_steps():
    env = AffordanceEnv(objects=["box-cube"], max_steps=2, target_effect="grasped")
    try:
        env.reset(seed=1)
        _, reward, terminated, truncated, info = env.step(BEHAVIORS.index("top-grasp"))
        if info["label"] == "grasped":
            assert terminated and reward == 1.0
        env.reset(seed=1)
        ends = [env.step(BEHAVIORS.index("push-forward"))[2:4] for _ in range(2)]
        assert ends[-1] in ((False, True), (True, False)) and ends[0] != (False, True)
    finally:
        env.close()
    env.close()  # twice is allowed
    with pytest.raises(RuntimeError, match="closed"):
        env.reset(seed=1)
    with pytest.raises(ValueError, match="no reachable placements"):
        AffordanceEnv(objects=["no-such-object"])
