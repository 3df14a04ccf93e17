"""``afford logs [SERVICE...]``: print services' logs."""

from __future__ import annotations

from afford.cli import common


def register(sub):
    parser = sub.add_parser(
        "logs", help="print services' logs (every service's when none is named)"
    )
    parser.add_argument("services", nargs="*").completer = common.service_names
    parser.add_argument("-f", "--follow", action="store_true", help="keep printing new lines")
    parser.add_argument("-n", "--tail", type=int, help="only the last N lines of each")
    return parser


def run(ctx, args) -> int:
    from afford.stack import local

    return local.cmd_logs(ctx.config, args.services, args.follow, args.tail)
