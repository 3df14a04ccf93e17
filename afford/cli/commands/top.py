"""``afford top``: per service, CPU, memory, message rates and RPC latency."""

from __future__ import annotations

from afford.cli import common


def register(sub):
    parser = sub.add_parser(
        "top", parents=[common.timed()], help="per service: CPU, memory, message rates, RPC latency"
    )
    parser.add_argument("--interval", type=float, default=2.0, help="seconds between rows")
    parser.add_argument("-n", "--count", type=int, default=0, help="tables to print (0: forever)")
    return parser


def run(ctx, args) -> int:
    from afford.bus import introspect

    return introspect.cmd_top(ctx.session, ctx.robot, args.interval, args.count, args.timeout)
