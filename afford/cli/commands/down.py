"""``afford down``: stop every service ``afford up`` started."""

from __future__ import annotations


def register(sub):
    return sub.add_parser("down", help="stop every service `afford up` started")


def run(ctx, args) -> int:
    from afford.stack import local

    return local.cmd_down(ctx.config)
