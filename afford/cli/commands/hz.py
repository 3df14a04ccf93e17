"""``afford hz KEY``: the rate of a stream, its jitter and losses (``ros2 topic hz``)."""

from __future__ import annotations

from afford.cli import common


def register(sub):
    parser = sub.add_parser(
        "hz",
        parents=[common.timed(), common.listing()],
        help="the rate of KEY's messages, their jitter and losses (like `ros2 topic hz`)",
    )
    parser.add_argument("key").completer = common.key_names
    parser.add_argument("--window", type=int, default=100, help="latest arrivals used (100)")
    parser.add_argument("-n", "--count", type=int, default=0, help="reports (0: until Ctrl-C)")
    parser.add_argument("--interval", type=float, default=1.0, help="seconds between reports")
    return parser


def run(ctx, args) -> int:
    from afford.bus.hz import cmd_hz

    if args.window < 2 or args.interval <= 0:
        return common.fail("hz", "--window must be >= 2 and --interval > 0")
    return cmd_hz(
        ctx.session, args.key, args.window, args.count, args.interval, args.json, args.timeout
    )
