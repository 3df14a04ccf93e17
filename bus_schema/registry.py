"""The registry of ports: every key with its kind and message types, so tools describe them.

Each domain module of bus_schema registers its ports when imported; ``all_ports()``
imports them all. An RPC port is registered with its ops: request type -> reply type.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field

from bus_schema.rpc import Help, HelpReply, Ping, Pong, Request, Stats, StatsReply, op_name

KINDS = ("rpc", "stream", "queryable", "liveliness")

#: Modules of bus_schema that declare ports; each calls ``register`` at import.
DOMAIN_MODULES = (
    "bus_schema.common",
    "bus_schema.sim",
    "bus_schema.vision",
    "bus_schema.calibration",
    "bus_schema.perception",
    "bus_schema.affordance",
    "bus_schema.experiment",
    "bus_schema.concept",
    "bus_schema.planner",
    "bus_schema.language",
    "bus_schema.console",
)


@dataclass(frozen=True)
class Port:
    """One port. ``template`` shows the key with ``{robot}`` and an optional ``[/{instance}]``.

    ops: for an RPC port, request type -> reply type (help and ping are added);
    message: for a stream or queryable, the type of the published or served message;
    congestion: ``block`` (commands, events: never dropped) or ``drop`` (frames: the
    newest matters, drops are counted from header sequence numbers);
    users: the services that call, read or follow the port (``afford graph`` draws them;
    a unit test checks them against the services' code). Tools and people use any port.
    """

    name: str
    template: str
    kind: str
    service: str
    doc: str
    ops: dict[type[Request], type] = field(default_factory=dict)
    message: type | None = None
    congestion: str = "block"
    users: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"port kind must be one of {KINDS}, got {self.kind!r}")
        if self.congestion not in ("block", "drop"):
            raise ValueError(f"congestion must be block or drop, got {self.congestion!r}")
        if self.kind == "rpc":
            self.ops.setdefault(Help, HelpReply)
            self.ops.setdefault(Ping, Pong)
            self.ops.setdefault(Stats, StatsReply)

    def op_names(self) -> list[str]:
        return [op_name(t) for t in self.ops]

    def type_names(self) -> str:
        if self.kind == "rpc":
            return ", ".join(f"{op_name(q)}->{r.__name__}" for q, r in self.ops.items())
        return self.message.__name__ if self.message is not None else "-"


_PORTS: dict[str, Port] = {}


def register(port: Port) -> Port:
    """Add a port; registering the same name twice with a different definition is an error."""
    existing = _PORTS.get(port.name)
    if existing is not None and existing != port:
        raise ValueError(f"port {port.name!r} is already registered differently")
    _PORTS[port.name] = port
    return port


def get(name: str) -> Port:
    all_ports()
    try:
        return _PORTS[name]
    except KeyError:
        raise KeyError(f"no port named {name!r}; known: {sorted(_PORTS)}") from None


def all_ports() -> list[Port]:
    """Every registered port (imports every domain module of bus_schema first)."""
    for module in DOMAIN_MODULES:
        importlib.import_module(module)
    return list(_PORTS.values())
