"""``afford swarm``: compose.yaml as a stack file for ``docker stack deploy`` on a swarm.

A swarm takes a subset of Compose: it refuses the long ``depends_on`` (with conditions)
that compose.yaml uses for ``docker compose up`` and ignores ``build``, ``restart`` and
``network_mode``. So the stack file is made from compose.yaml, the one description of the
stack, for the environment it is made in:

- variables interpolated as Compose would (``${VAR:-default}``), bind-mount sources made
  absolute (relative to the compose file's folder), ``x-`` extension keys dropped;
- ``depends_on`` dropped: the services wait on the bus for what they need (a Kinect for
  its simulator's scene, a replica for a simulator to pair with), and a service that
  exits early is restarted by the swarm (``deploy.restart_policy: on-failure``);
- every service on Docker's ``host`` network (attached as an external network, the stack
  form of ``network_mode: host``), so the endpoints are those of ``docker compose up``;
- the services labelled ``afford.worker`` (simulator, Kinect, calibration, perception) as
  replicated services of ``workers`` replicas with ``AFFORD_INSTANCE=auto``: the replicas
  name and pair themselves (``services/common/instance.py``); the rest one replica each.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import yaml

from afford.stack.compose import WORKER_LABEL, environment_of, interpolate_all, is_worker

DROPPED = ("build", "depends_on", "network_mode", "restart", "container_name")
NETWORK = "hostnet"


def stack(
    compose: str | os.PathLike[str], workers: int = 1, environ: Mapping[str, str] | None = None
) -> dict:
    """The stack file (a map) for ``compose`` with ``workers`` replicas of each worker."""
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    environ = os.environ if environ is None else environ
    path = Path(compose).resolve()
    doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    if not isinstance(doc, dict) or not isinstance(doc.get("services"), dict):
        raise ValueError(f"{path}: no `services` map")
    services = {}
    for name, raw in doc["services"].items():
        raw = interpolate_all(dict(raw or {}), environ)
        service = {k: v for k, v in raw.items() if k not in DROPPED}
        worker = is_worker(raw)
        env = environment_of(raw)
        if worker and workers > 1:
            env["AFFORD_INSTANCE"] = "auto"
        service["environment"] = env
        service["volumes"] = [_absolute(v, path.parent) for v in service.get("volumes") or []]
        if not service["volumes"]:
            del service["volumes"]
        service["networks"] = [NETWORK]
        service["deploy"] = {
            "replicas": workers if worker else 1,
            "restart_policy": {"condition": "on-failure", "delay": "2s"},
            "labels": {WORKER_LABEL: "true"} if worker else {},
        }
        services[name] = service
    return {
        "version": "3.8",
        "services": services,
        "networks": {NETWORK: {"external": True, "name": "host"}},
    }


def _absolute(volume: str, base: Path) -> str:
    """``SRC:DST[:MODE]`` with a relative bind source made absolute against ``base``."""
    source, sep, rest = str(volume).partition(":")
    if sep and (source.startswith("./") or source.startswith("../") or source == "."):
        source = str((base / source).resolve())
    return source + sep + rest


def cmd_swarm(compose: str | os.PathLike[str], workers: int, output: str | None) -> int:
    head = f"# made by `afford swarm` from {Path(compose).name}: docker stack deploy -c FILE NAME"
    text = head + "\n" + yaml.safe_dump(stack(compose, workers), sort_keys=False)
    if output:
        Path(output).write_text(text, encoding="utf-8")
        print(f"wrote {output}: deploy it with `docker stack deploy -c {output} afford`")
    else:
        print(text, end="")
    return 0
