"""``afford restart SERVICE``: stop one service of the stack and start it again."""

from __future__ import annotations

from afford.cli import common


def register(sub):
    parser = sub.add_parser(
        "restart", help="stop one service of the stack and start it again (a new pid)"
    )
    parser.add_argument("service").completer = common.service_names
    parser.add_argument("--timeout", type=float, default=90.0, help="seconds (default 90)")
    return parser


def run(ctx, args) -> int:
    from afford.stack import local

    return local.cmd_restart(ctx.config, args.service, args.timeout)
