"""``afford wait SERVICE[/INSTANCE]``: wait for a service's liveliness token."""

from __future__ import annotations

from afford.cli import common


def register(sub):
    parser = sub.add_parser(
        "wait", parents=[common.timed()], help="wait for SERVICE[/INSTANCE]'s liveliness token"
    )
    parser.add_argument("service").completer = common.service_names
    return parser


def run(ctx, args) -> int:
    from afford.bus import verbs

    return verbs.cmd_wait(ctx.session, ctx.robot, args.service, args.timeout)
