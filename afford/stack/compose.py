"""Read compose.yaml as the local launcher needs it: commands, environment, dependencies.

Only what a local process needs is taken (command, environment, depends_on, restart,
healthcheck); Docker-only keys (image, build, volumes, network_mode) are ignored here.
Variables are interpolated as Compose does: ``${VAR}``, ``${VAR:-default}``, ``$$``.
"""

from __future__ import annotations

import dataclasses
import os
import re
import shlex
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import yaml

_VAR = re.compile(r"\$\$|\$\{(?P<name>[A-Za-z_][A-Za-z0-9_]*)(?::?-(?P<default>[^}]*))?\}")

RESTART_POLICIES = ("no", "always", "on-failure", "unless-stopped")
WORKER_LABEL = "afford.worker"


@dataclass(frozen=True)
class ServiceSpec:
    """One compose service as a local process."""

    name: str
    command: list[str]
    environment: dict[str, str] = field(default_factory=dict)
    depends_on: tuple[str, ...] = ()
    restart: str = "no"
    healthcheck: list[str] = field(default_factory=list)
    worker: bool = False  # label afford.worker: one copy per simulator worker
    instance: str | None = None  # set on the copies ``replicate`` makes

    @property
    def label(self) -> str:
        """The name the launcher shows and logs under: ``simulator`` or ``simulator@w2``."""
        return self.name if self.instance is None else f"{self.name}@{self.instance}"


def interpolate(text: str, environ: Mapping[str, str]) -> str:
    """Substitute ``${VAR}`` and ``${VAR:-default}`` from ``environ``; ``$$`` is a dollar."""

    def sub(match: re.Match[str]) -> str:
        if match.group(0) == "$$":
            return "$"
        value = environ.get(match.group("name"))
        if value is None or (value == "" and ":-" in match.group(0)):
            return match.group("default") or ""
        return value

    return _VAR.sub(sub, text)


def interpolate_all(value: object, environ: Mapping[str, str]) -> object:
    """``interpolate`` over every string of a parsed YAML value (lists, maps)."""
    if isinstance(value, str):
        return interpolate(value, environ)
    if isinstance(value, list):
        return [interpolate_all(v, environ) for v in value]
    if isinstance(value, dict):
        return {k: interpolate_all(v, environ) for k, v in value.items()}
    return value


def load_compose(path: str | os.PathLike[str], environ: Mapping[str, str] | None = None):
    """Parse ``path`` into ServiceSpecs in dependency order (dependencies first).

    Raises ValueError naming the service and key for anything the launcher cannot run.
    """
    environ = os.environ if environ is None else environ
    with open(Path(path), encoding="utf-8") as handle:
        doc = yaml.safe_load(handle)
    if not isinstance(doc, dict) or not isinstance(doc.get("services"), dict):
        raise ValueError(f"{path}: no `services` map")
    specs = {}
    for name, raw in doc["services"].items():
        raw = interpolate_all(raw or {}, environ)
        specs[name] = _service(str(path), name, raw)
    for spec in specs.values():
        for dep in spec.depends_on:
            if dep not in specs:
                raise ValueError(f"{path}: service {spec.name} depends on unknown service {dep}")
    return topological(specs)


def _service(path: str, name: str, raw: dict) -> ServiceSpec:
    where = f"{path}: services.{name}"
    command = raw.get("command")
    if isinstance(command, str):
        command = shlex.split(command)
    if not command or not all(isinstance(c, str) for c in command):
        raise ValueError(f"{where}.command must be a non-empty list of strings")
    env = environment_of(raw)
    deps = raw.get("depends_on") or ()
    deps = tuple(deps.keys() if isinstance(deps, dict) else deps)
    restart = str(raw.get("restart", "no")).split(":")[0]
    if restart not in RESTART_POLICIES:
        raise ValueError(f"{where}.restart must be one of {RESTART_POLICIES}, got {restart!r}")
    worker = is_worker(raw)
    test = (raw.get("healthcheck") or {}).get("test") or []
    if isinstance(test, str):
        test = ["CMD-SHELL", test]
    return ServiceSpec(
        name=name,
        command=list(command),
        environment=env,
        depends_on=deps,
        restart=restart,
        healthcheck=list(test),
        worker=worker,
    )


def _pairs(value) -> dict:
    """A compose map given as a map or as a list of ``KEY=VALUE`` strings."""
    value = value or {}
    if isinstance(value, list):
        return dict(item.split("=", 1) if "=" in item else (item, "") for item in value)
    return dict(value)


def environment_of(raw: dict) -> dict[str, str]:
    """A service's environment as strings (a missing value is the empty string)."""
    return {str(k): "" if v is None else str(v) for k, v in _pairs(raw.get("environment")).items()}


def is_worker(raw: dict) -> bool:
    """Whether a service carries the ``afford.worker`` label (one copy per worker)."""
    return str(_pairs(raw.get("labels")).get(WORKER_LABEL, "false")).lower() == "true"


def topological(specs: dict[str, ServiceSpec]) -> list[ServiceSpec]:
    """Order services so each comes after what it depends on; a cycle is an error."""
    order: list[ServiceSpec] = []
    state: dict[str, str] = {}

    def visit(name: str, chain: tuple[str, ...]) -> None:
        if state.get(name) == "done":
            return
        if state.get(name) == "visiting":
            raise ValueError(f"dependency cycle: {' -> '.join(chain + (name,))}")
        state[name] = "visiting"
        for dep in specs[name].depends_on:
            visit(dep, chain + (name,))
        state[name] = "done"
        order.append(specs[name])

    for name in specs:
        visit(name, ())
    return order


def select(specs: list[ServiceSpec], names: list[str]) -> list[ServiceSpec]:
    """The named services plus everything they depend on, in start order."""
    if not names:
        return specs
    by_name = {s.name: s for s in specs}
    unknown = [n for n in names if n not in by_name]
    if unknown:
        raise ValueError(f"unknown services {unknown}; compose.yaml has {sorted(by_name)}")
    wanted: set[str] = set()

    def add(name: str) -> None:
        if name not in wanted:
            wanted.add(name)
            for dep in by_name[name].depends_on:
                add(dep)

    for name in names:
        add(name)
    return [s for s in specs if s.name in wanted]


def instance_name(k: int) -> str:
    """The instance segment of worker ``k`` (1-based) when the stack runs several."""
    return f"w{k}"


def replicate(specs: list[ServiceSpec], workers: int) -> list[ServiceSpec]:
    """One copy of every worker service per worker, each with its own AFFORD_INSTANCE.

    With one worker the stack is unchanged (the unscaled instance). With N > 1 each service
    labelled ``afford.worker`` becomes N copies (instances w1..wN) placed where the original
    was, so the start order still puts a copy after the copies it depends on.
    """
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    if workers == 1:
        return specs
    out = []
    for spec in specs:
        if not spec.worker:  # acts through the first worker (the planner, the language service)
            out.append(
                dataclasses.replace(
                    spec, environment=dict(spec.environment, AFFORD_WORKER=instance_name(1))
                )
            )
            continue
        for k in range(1, workers + 1):
            env = dict(spec.environment, AFFORD_INSTANCE=instance_name(k))
            out.append(dataclasses.replace(spec, environment=env, instance=instance_name(k)))
    return out
