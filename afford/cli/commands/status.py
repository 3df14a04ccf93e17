"""``afford status``: the state of the services ``afford up`` started."""

from __future__ import annotations

from afford.cli import common


def register(sub):
    return sub.add_parser(
        "status", parents=[common.listing()], help="state of the services started by `afford up`"
    )


def run(ctx, args) -> int:
    from afford.stack import local

    return local.cmd_status(ctx.config, args.json)
