"""``afford list``: live services and instances (``yarp name list``)."""

from __future__ import annotations

from afford.cli import common


def register(sub):
    return sub.add_parser(
        "list",
        parents=[common.timed(), common.listing()],
        help="live services and instances (like `yarp name list`)",
    )


def run(ctx, args) -> int:
    from afford.bus import verbs

    return verbs.cmd_list(ctx.session, ctx.robot, args.json)
