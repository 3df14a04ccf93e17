"""``afford read KEY``: messages on a key as one-line JSON (``yarp read``)."""

from __future__ import annotations

from afford.cli import common


def register(sub):
    parser = sub.add_parser(
        "read",
        parents=[common.timed()],
        help="print messages on KEY as one-line JSON (like `yarp read`, `ros2 topic echo`)",
    )
    parser.add_argument("key").completer = common.key_names
    parser.add_argument("--envelope", action="store_true", help="show headers (seq, time, drops)")
    parser.add_argument("-n", "--count", type=int, help="stop after N messages")
    parser.add_argument("--field", default="", help="only this field, a dotted path: header.seq")
    return parser


def run(ctx, args) -> int:
    from afford.bus import verbs

    return verbs.cmd_read(ctx.session, args.key, args.envelope, args.count, args.field)
