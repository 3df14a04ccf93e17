"""``afford ports``: every port of the contract with its message types."""

from __future__ import annotations

from afford.cli import common


def register(sub):
    return sub.add_parser(
        "ports",
        parents=[common.listing()],
        help="every port with its message types, from bus_schema",
    )


def run(ctx, args) -> int:
    from afford.bus import verbs

    return verbs.cmd_ports(ctx.robot, args.json)
