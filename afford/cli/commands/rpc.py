"""``afford rpc KEY JSON``: one request to an RPC port (``yarp rpc``)."""

from __future__ import annotations

from afford.cli import common


def register(sub):
    parser = sub.add_parser(
        "rpc", parents=[common.timed()], help="send one request to an RPC port (like `yarp rpc`)"
    )
    parser.add_argument("key").completer = common.key_names
    parser.add_argument("json", help="request map as JSON, or `help`")
    return parser


def run(ctx, args) -> int:
    from afford.bus import verbs

    return verbs.cmd_rpc(ctx.session, args.key, args.json, args.timeout)
