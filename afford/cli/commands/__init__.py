"""One module per ``afford`` command, each with ``register(subparsers)`` (its parser) and
``run(ctx, args)`` (what it does, given the ``Context``); ``COMMANDS`` is the order of the
help."""

from __future__ import annotations

import importlib
from types import ModuleType

#: the commands by room: the stack, the bus tools, the experiment
COMMANDS = (
    "up", "down", "status", "restart", "logs", "run", "swarm", "ports", "completion", "bag",
    "list", "ping", "wait", "read", "write", "hz", "rpc", "get", "record", "replay", "view",
    "graph", "top",
    "collect", "export", "learn", "evaluate", "novel", "ask", "console", "demo", "report",
)  # fmt: skip


def modules() -> list[ModuleType]:
    return [importlib.import_module(f"{__name__}.{name}") for name in COMMANDS]
