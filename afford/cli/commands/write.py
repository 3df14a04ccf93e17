"""``afford write KEY JSON``: publish a message, once or at a rate (``yarp write``)."""

from __future__ import annotations

import os

from afford.cli import common


def register(sub):
    parser = sub.add_parser(
        "write",
        parents=[common.timed()],
        help="publish a JSON message on KEY, once or at a rate (like `yarp write`)",
    )
    parser.add_argument("key").completer = common.key_names
    parser.add_argument("json")
    parser.add_argument("--rate", type=float, default=0.0, help="Hz (default: once)")
    parser.add_argument(
        "-n", "--count", type=int, default=0, help="messages at --rate (0: until Ctrl-C)"
    )
    return parser


def run(ctx, args) -> int:
    from afford.bus import verbs

    return verbs.cmd_write(
        ctx.session, args.key, args.json, f"cli/{os.getpid()}", args.rate, args.count
    )
