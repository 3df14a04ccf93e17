"""``afford console``: the URL of the browser console."""

from __future__ import annotations

from afford.cli import common


def register(sub):
    return sub.add_parser(
        "console",
        parents=[common.timed(), common.listing()],
        help="print the URL of the browser console (the page that shows what the robot sees "
        "and talks with it)",
    )


def run(ctx, args) -> int:
    from afford.bus import verbs

    return verbs.cmd_console(ctx.session, ctx.robot, args.json, args.timeout)
