"""The names a notebook starts from, at ``afford``'s front door, and the old module paths
still working for one release with a deprecation warning."""

from __future__ import annotations

import subprocess
import sys

import pytest

import afford
from tests.procs import REPO


def test_the_front_door_names_the_modules_objects():
    from afford.experiment import data
    from afford.experiment import gym as afford_gym
    from services.common.client import Client

    assert afford.__all__ == ["ENV_ID", "AffordanceEnv", "Client", "load_run"]
    assert afford.load_run is data.load_run
    assert afford.Client is Client
    assert afford.AffordanceEnv is afford_gym.AffordanceEnv
    assert set(afford.__all__) <= set(dir(afford))
    with pytest.raises(AttributeError, match="no attribute 'Clinet'"):
        afford.Clinet  # noqa: B018


def test_the_env_id_makes_the_environment():
    import gymnasium

    from afford import ENV_ID, AffordanceEnv

    assert gymnasium.spec(ENV_ID).entry_point == "afford.experiment.gym:AffordanceEnv"
    assert AffordanceEnv.metadata is not None


def _python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-W", "default::DeprecationWarning", "-c", code],
        cwd=REPO, capture_output=True, text=True, timeout=120,
    )  # fmt: skip


@pytest.mark.parametrize(
    ("old", "name", "new"),
    [
        ("afford.data", "load_run", "afford.experiment.data"),
        ("afford.gym", "AffordanceEnv", "afford.experiment.gym"),
    ],
)
def test_the_old_paths_work_and_say_they_are_deprecated(old, name, new):
    code = f"import {old} as old, {new} as new; assert old.{name} is new.{name}"
    if old == "afford.gym":
        code += "; import gymnasium; print(gymnasium.spec('afford/Affordance-v0').id)"
    done = _python(code)
    assert done.returncode == 0, done.stderr
    assert "DeprecationWarning" in done.stderr and f"{old} is deprecated" in done.stderr
    if old == "afford.gym":  # the old import still registers the id
        assert done.stdout.strip() == "afford/Affordance-v0"
    quiet = _python(f"from afford import {name}")  # the front door: no warning
    assert quiet.returncode == 0 and "Deprecation" not in quiet.stderr, quiet.stderr
