"""Configuration loading and the compose file as the local launcher reads it."""

from __future__ import annotations

import dataclasses
import shutil
import subprocess

import pytest

from afford.stack.compose import interpolate, load_compose, select
from services.common.config import ServiceConfig, load_config
from tests.procs import REPO


@dataclasses.dataclass(frozen=True)
class SimLikeConfig(ServiceConfig):
    gui: bool = False
    rate_hz: float = 30.0
    seed: int = 0


def test_defaults_run_without_anything_set():
    config = load_config(SimLikeConfig, "simulator", environ={})
    assert config.router == "tcp/127.0.0.1:7447" and config.instance is None
    assert config.instance_name == "main" and config.rate_hz == 30.0


def test_toml_then_environment(tmp_path):
    toml = tmp_path / "afford.toml"
    toml.write_text('[common]\nrobot = "r1"\nseed = 3\n[simulator]\nseed = 7\nrate_hz = 60\n')
    env = {"AFFORD_CONFIG": str(toml), "AFFORD_GUI": "yes", "AFFORD_INSTANCE": "w2"}
    config = load_config(SimLikeConfig, "simulator", environ=env)
    assert (config.robot, config.seed, config.rate_hz, config.gui) == ("r1", 7, 60.0, True)
    assert config.instance == "w2"
    assert load_config(SimLikeConfig, "simulator", environ={**env, "AFFORD_SEED": "11"}).seed == 11


def test_bad_values_name_the_variable(tmp_path):
    with pytest.raises(ValueError, match="AFFORD_RATE_HZ"):
        load_config(SimLikeConfig, "simulator", environ={"AFFORD_RATE_HZ": "fast"})
    with pytest.raises(ValueError, match="AFFORD_GUI"):
        load_config(SimLikeConfig, "simulator", environ={"AFFORD_GUI": "maybe"})
    toml = tmp_path / "bad.toml"
    toml.write_text("[simulator]\nspeeed = 1\n")
    with pytest.raises(ValueError, match="speeed"):
        load_config(SimLikeConfig, "simulator", environ={"AFFORD_CONFIG": str(toml)})


def test_interpolation_like_compose():
    env = {"A": "1", "EMPTY": ""}
    assert interpolate("${A}-${B:-2}-${EMPTY:-3}-${EMPTY-4}-$$", env) == "1-2-3--$"


def test_repository_compose_starts_with_the_router():
    specs = load_compose(REPO / "compose.yaml", environ={})
    assert specs[0].name == "router"
    assert specs[0].command == ["python", "-m", "services.router"]
    assert specs[0].environment["AFFORD_ROUTER_LISTEN"] == "tcp/127.0.0.1:7447"
    assert specs[0].restart == "on-failure"


def test_dependency_order_selection_and_cycles(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text(
        "services:\n"
        "  b: {command: [x], depends_on: {a: {condition: service_healthy}}}\n"
        "  c: {command: [x], depends_on: [b]}\n"
        "  a: {command: [x]}\n"
        "  d: {command: [x]}\n"
    )
    assert [s.name for s in load_compose(path, {})] == ["a", "b", "c", "d"]
    assert [s.name for s in select(load_compose(path, {}), ["c"])] == ["a", "b", "c"]
    with pytest.raises(ValueError, match="unknown services"):
        select(load_compose(path, {}), ["zz"])
    path.write_text(
        "services:\n  a: {command: [x], depends_on: [b]}\n  b: {command: [x], depends_on: [a]}\n"
    )
    with pytest.raises(ValueError, match="cycle"):
        load_compose(path, {})


def test_compose_file_passes_docker_compose_schema_check():
    """Debian's docker-compose validates the file offline and rejects unknown keys."""
    tool = shutil.which("docker-compose")
    assert tool, "docker-compose (Debian package) is needed: scripts/setup.sh installs it"
    out = subprocess.run(
        [tool, "-f", str(REPO / "compose.yaml"), "config", "--quiet"],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=60,
    )
    assert out.returncode == 0, out.stderr
    bad = REPO / "tests" / "fixtures" / "compose.echo.yaml"
    broken = subprocess.run(
        [tool, "-f", "-", "config", "--quiet"],
        input=bad.read_text().replace(
            "restart: on-failure", "restart: on-failure\n    restrat: 1", 1
        ),
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=60,
    )
    assert broken.returncode != 0 and "restrat" in broken.stderr


def test_swarm_stack_file_from_compose(tmp_path):
    """`afford swarm`: what a swarm refuses or ignores is gone, the worker services are
    replicated and name themselves, everything is on Docker's host network, a relative
    bind source is absolute; the file passes the Compose v3.8 schema check offline."""
    import yaml

    from afford.stack.swarm import stack

    env = {"AFFORD_ROUTER": "tcp/127.0.0.1:7999"}
    doc = stack(REPO / "compose.yaml", workers=2, environ=env)
    services = doc["services"]
    assert set(services) == {s.name for s in load_compose(REPO / "compose.yaml", env)}
    assert not any(k.startswith("x-") for k in doc)
    workers = {"simulator", "kinect", "calibration", "perception"}
    for name, service in services.items():
        assert not {"depends_on", "network_mode", "build", "restart"} & set(service), name
        assert service["networks"] == ["hostnet"]
        assert service["environment"]["AFFORD_ROUTER"] == "tcp/127.0.0.1:7999"
        assert service["deploy"]["replicas"] == (2 if name in workers else 1), name
        assert (service["environment"].get("AFFORD_INSTANCE") == "auto") == (name in workers)
        source = service["volumes"][0].split(":")[0]
        assert source == str((REPO / "data").resolve()), source
    assert doc["networks"]["hostnet"] == {"external": True, "name": "host"}
    one = stack(REPO / "compose.yaml", workers=1, environ=env)["services"]["simulator"]
    assert one["deploy"]["replicas"] == 1 and one["environment"]["AFFORD_INSTANCE"] == ""
    with pytest.raises(ValueError, match="workers"):
        stack(REPO / "compose.yaml", workers=0)
    path = tmp_path / "stack.yaml"
    path.write_text(yaml.safe_dump(doc))
    checked = subprocess.run(
        [shutil.which("docker-compose"), "-f", str(path), "config", "--quiet"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert checked.returncode == 0, checked.stderr
