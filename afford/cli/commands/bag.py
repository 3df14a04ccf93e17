"""``afford bag info FILE.mcap``: what a recording holds."""

from __future__ import annotations

from pathlib import Path

from afford.cli import common


def register(sub):
    parser = sub.add_parser("bag", help="what a recording holds (bag info FILE.mcap)")
    bag_sub = parser.add_subparsers(dest="bag_command", required=True, metavar="COMMAND")
    info = bag_sub.add_parser(
        "info", parents=[common.listing()], help="keys, counts, rates, duration and manifest"
    )
    info.add_argument("file", type=Path)
    return parser


def run(ctx, args) -> int:
    from afford.bus.bag import cmd_bag_info  # mcap: loaded only by the commands that use it

    return cmd_bag_info(args.file, args.json)
