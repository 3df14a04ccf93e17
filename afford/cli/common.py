"""What the ``afford`` commands share: the parent parsers of the common options, tab
completion of service names and keys, the version and the compose file."""

from __future__ import annotations

import argparse
import os
import sys

from bus_schema.sim import ENGINES  # noqa: F401  (the simulator's engines, for --engine)


def timed() -> argparse.ArgumentParser:
    """The parent parser of ``--timeout`` (seconds to wait on the bus)."""
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("--timeout", type=float, default=10.0, help="seconds to wait (default 10)")
    return parser


def listing() -> argparse.ArgumentParser:
    """The parent parser of ``--json`` (one JSON document, for scripts)."""
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("--json", action="store_true", help="one JSON document, for scripts")
    return parser


def version() -> str:
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed

    from afford.bus.record import git_commit

    try:
        number = installed("afford")
    except PackageNotFoundError:
        number = "not installed"
    return f"afford {number} (commit {git_commit()[:12]}, Python {sys.version.split()[0]})"


class Version(argparse.Action):
    def __init__(self, option_strings, dest, **kw):
        super().__init__(option_strings, dest, nargs=0, **kw)

    def __call__(self, parser, namespace, values, option_string=None):
        print(version())
        parser.exit()


def service_names(prefix: str, parsed_args: argparse.Namespace, **_) -> list[str]:
    """Tab completion of service names: those of the running stack, else the compose
    file's."""
    from afford.stack import local
    from afford.stack.launcher import LauncherConfig
    from services.common.config import load_config

    state = local.read_state(load_config(LauncherConfig, "launcher"))
    if state:
        names = list(state["services"])
    else:
        from afford.stack.compose import load_compose

        names = [spec.name for spec in load_compose(local.default_compose())]
    return [n for n in names if n.startswith(prefix)]


def key_names(prefix: str, **_) -> list[str]:
    """Tab completion of keys: every port's key of the contract (robot icub)."""
    from bus_schema import registry

    found = set()
    for port in registry.all_ports():
        template = port.template.replace("{robot}", os.environ.get("AFFORD_ROBOT", "icub"))
        found.add(template.replace("[/{instance}]", ""))
    return sorted(k for k in found if k.startswith(prefix))


def compose_file(args: argparse.Namespace):
    """``--file``, else the compose.yaml the stack uses by default."""
    from afford.stack import local

    return args.file or local.default_compose()


def fail(command: str, message: str, code: int = 2) -> int:
    """Say why a command refused (on stderr, named by the command) and return its status."""
    print(f"afford {command}: {message}", file=sys.stderr)
    return code


def use_engine(engine: str | None) -> None:
    """``--engine``: the simulators this command starts run it (``AFFORD_ENGINE``, which
    compose.yaml hands to every simulator)."""
    if engine:
        os.environ["AFFORD_ENGINE"] = engine
