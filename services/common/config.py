"""Service configuration: a dataclass with defaults that run, overridden by a TOML file
(``AFFORD_CONFIG``) and then by ``AFFORD_<FIELD>`` environment variables.

The TOML file has a ``[common]`` table and one table per service (``[simulator]``);
the service's table wins over ``[common]``, the environment wins over both.
"""

from __future__ import annotations

import dataclasses
import os
import tomllib
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

PREFIX = "AFFORD_"

C = TypeVar("C", bound="ServiceConfig")


@dataclasses.dataclass(frozen=True)
class ServiceConfig:
    """What every service reads at start.

    router: Zenoh endpoint of the router to connect to (client mode);
    robot: first key segment; instance: worker id (None = unscaled, key without instance);
    log_level: logging level name; data_dir: where stores, models and run folders live;
    rpc_workers: threads answering queries concurrently;
    close_timeout: seconds to wait for the Zenoh session to close before exiting anyway;
    worker: the simulator worker a service that is not one acts through (the planner, the
    language service; None = the unscaled one, or the service's own instance).
    """

    router: str = "tcp/127.0.0.1:7447"
    robot: str = "icub"
    instance: str | None = None
    log_level: str = "INFO"
    data_dir: str = "data"
    rpc_workers: int = 8
    close_timeout: float = 2.0
    worker: str | None = None

    @property
    def worker_instance(self) -> str | None:
        """The worker instance to talk to: ``worker``, else the service's own instance."""
        return self.worker or self.instance

    @property
    def instance_name(self) -> str:
        """Instance as it appears in liveliness tokens (``main`` when unscaled)."""
        return self.instance or "main"


def load_config(
    cls: type[C],
    service: str,
    environ: Mapping[str, str] | None = None,
    toml_path: str | os.PathLike[str] | None = None,
) -> C:
    """Build ``cls`` from its defaults, the TOML file, then the environment.

    Raises ValueError naming the variable when a value does not parse as its field's type.
    """
    environ = os.environ if environ is None else environ
    values: dict[str, Any] = {}
    path = toml_path or environ.get(PREFIX + "CONFIG")
    if path:
        with open(Path(path), "rb") as handle:
            doc = tomllib.load(handle)
        for table in ("common", service):
            section = doc.get(table, {})
            if not isinstance(section, dict):
                raise ValueError(f"{path}: [{table}] must be a table")
            values.update(section)
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = set(values) - set(fields)
    if unknown:
        raise ValueError(f"{path}: unknown settings {sorted(unknown)}; known: {sorted(fields)}")
    for name in fields:
        var = PREFIX + name.upper()
        if var in environ:
            values[name] = environ[var]
    parsed = {}
    for name, raw in values.items():
        try:
            parsed[name] = _parse(raw, hints[name])
        except ValueError as exc:
            raise ValueError(f"{PREFIX}{name.upper()}: {exc}") from None
    return cls(**parsed)


def _parse(raw: Any, tp: Any) -> Any:
    args = typing.get_args(tp)
    if type(None) in args:  # Optional[X]
        if raw is None or (isinstance(raw, str) and raw.strip().lower() in ("", "none", "null")):
            return None
        (tp,) = [a for a in args if a is not type(None)]
    if not isinstance(raw, str):
        if tp is float and isinstance(raw, int):
            return float(raw)
        if not isinstance(raw, tp):
            raise ValueError(f"expected {tp.__name__}, got {raw!r}")
        return raw
    if tp is bool:
        text = raw.strip().lower()
        if text in ("1", "true", "yes", "on"):
            return True
        if text in ("0", "false", "no", "off", ""):
            return False
        raise ValueError(f"expected a boolean (1/0, true/false), got {raw!r}")
    if tp in (int, float):
        try:
            return tp(raw)
        except ValueError:
            raise ValueError(f"expected {tp.__name__}, got {raw!r}") from None
    return raw
