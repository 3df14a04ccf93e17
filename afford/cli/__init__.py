# PYTHON_ARGCOMPLETE_OK  (argcomplete's global completion finds the marker here)
"""``afford``: bring the stack up and down, and watch and poke its ports (the YARP tools).

``afford --help`` lists every command (``afford.cli.commands.COMMANDS``, by room: the stack,
the bus tools, the experiment) and ``afford COMMAND --help`` its options; each command is a
module of ``afford.cli.commands``. The router endpoint comes from ``--router`` or
``AFFORD_ROUTER`` (tcp/127.0.0.1:7447).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys

from afford.cli import common
from afford.cli.commands import modules
from afford.cli.context import Context, NoBus
from afford.stack.launcher import LauncherConfig
from services.common.config import load_config


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="afford", description=__doc__.split("\n")[0])
    parser.add_argument("--router", help="Zenoh router endpoint (default: $AFFORD_ROUTER)")
    parser.add_argument(
        "--version", action=common.Version, help="the package version, commit and Python; exit"
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in modules():
        module.register(sub).set_defaults(handler=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    if "_ARGCOMPLETE" in os.environ:  # the shell asks for completions: answer and exit
        import argcomplete

        argcomplete.autocomplete(parser)
    args = parser.parse_args(argv)
    try:
        config = load_config(LauncherConfig, "launcher")
        if args.router:  # the command's own endpoint; the launcher's children are told it
            config = dataclasses.replace(config, router=args.router)
        ctx = Context(config)
    except ValueError as exc:
        print(f"afford: {exc}", file=sys.stderr)
        return 2
    try:
        return args.handler(ctx, args)
    except NoBus as exc:
        print(f"afford: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # the reader went away (`afford rpc ... | head`): stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # so the interpreter's last flush is quiet too
        return 141  # what a shell reports for SIGPIPE
    finally:
        ctx.close()
