"""``afford record KEYS -o FILE.mcap``: bus traffic to an MCAP file."""

from __future__ import annotations

from pathlib import Path

from afford.cli import common


def register(sub):
    parser = sub.add_parser("record", help="write bus traffic on KEYS to an MCAP file")
    parser.add_argument(
        "keys", nargs="+", help="key expressions (wildcards allowed)"
    ).completer = common.key_names
    parser.add_argument("-o", "--output", type=Path, required=True, help="the .mcap file")
    parser.add_argument("--duration", type=float, default=0.0, help="seconds (0: until Ctrl-C)")
    parser.add_argument("-n", "--count", type=int, default=0, help="messages (0: no limit)")
    return parser


def run(ctx, args) -> int:
    from afford.bus import record

    return record.cmd_record(
        ctx.session, ctx.robot, ctx.config.router, args.keys, args.output, args.duration,
        args.count,
    )  # fmt: skip
