"""``afford ask TEXT``: a question or a command to the robot in English."""

from __future__ import annotations

from afford.cli import common


def register(sub):
    parser = sub.add_parser(
        "ask",
        parents=[common.timed()],
        help='ask the robot a question or give it a command in English: afford ask "what is '
        'object 1?"',
    )
    parser.add_argument("text", nargs="+")
    return parser


def run(ctx, args) -> int:
    from afford.bus import verbs

    return verbs.cmd_ask(ctx.session, ctx.robot, " ".join(args.text), args.timeout)
