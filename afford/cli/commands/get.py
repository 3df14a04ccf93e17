"""``afford get KEY``: what a queryable serves (latched state)."""

from __future__ import annotations

from afford.cli import common


def register(sub):
    parser = sub.add_parser(
        "get", parents=[common.timed()], help="print what a queryable serves (latched state)"
    )
    parser.add_argument("key").completer = common.key_names
    return parser


def run(ctx, args) -> int:
    from afford.bus import verbs

    return verbs.cmd_get(ctx.session, args.key, args.timeout)
