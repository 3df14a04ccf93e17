"""``afford ping SERVICE[/INSTANCE]``: round trips to a service's RPC port."""

from __future__ import annotations

from afford.cli import common


def register(sub):
    parser = sub.add_parser(
        "ping", parents=[common.timed()], help="round trips to SERVICE[/INSTANCE]'s RPC port"
    )
    parser.add_argument("service").completer = common.service_names
    parser.add_argument("-n", "--count", type=int, default=3)
    parser.add_argument("--rate", action="store_true", help="ping flat out for 3 s, print the rate")
    return parser


def run(ctx, args) -> int:
    from afford.bus import verbs

    return verbs.cmd_ping(ctx.session, ctx.robot, args.service, args.count, args.rate, args.timeout)
