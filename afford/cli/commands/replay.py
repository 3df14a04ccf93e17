"""``afford replay FILE.mcap``: republish a recording on its keys."""

from __future__ import annotations

from pathlib import Path

from afford.cli import common


def register(sub):
    parser = sub.add_parser("replay", help="republish an MCAP recording on its keys")
    parser.add_argument("file", type=Path)
    parser.add_argument("--speed", type=float, default=1.0, help="2: twice as fast; 0: at once")
    parser.add_argument(
        "--replace", help="play only these services' ports, e.g. simulator,kinect (default: all)"
    )
    parser.add_argument(
        "--keys", nargs="+", help="only keys matching these expressions"
    ).completer = common.key_names
    parser.add_argument("--start", type=float, default=0.0, help="from S seconds in")
    parser.add_argument("--loop", action="store_true", help="from the start again, until Ctrl-C")
    return parser


def run(ctx, args) -> int:
    from afford.bus import record

    replace = set(args.replace.split(",")) if args.replace else None
    return record.cmd_replay(
        ctx.session, ctx.robot, args.file, args.speed, replace, args.keys, args.start, args.loop
    )
