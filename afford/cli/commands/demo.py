"""``afford demo``: Fig. 4.3 planned and executed; success over random goals; tools offered."""

from __future__ import annotations


def register(sub):
    parser = sub.add_parser(
        "demo",
        help="Fig. 4.3 planned and executed with each distance; "
        "--goals N: success rates over N random goals",
    )
    parser.add_argument("--goals", type=int, default=0)
    parser.add_argument(
        "--tools",
        type=int,
        default=0,
        metavar="N",
        help="N far objects to move left or right: the hand only, with the pole offered, then "
        "choosing what to hold",
    )
    parser.add_argument("--seed", type=int, default=0)
    return parser


def run(ctx, args) -> int:
    if args.tools:
        from afford.experiment import demo_tools

        return demo_tools.cmd_demo_tools(ctx.session, ctx.config, args.tools, args.seed)
    from afford.experiment import demo

    return demo.cmd_demo(ctx.session, ctx.config, args.goals, args.seed)
