"""``afford report``: the thesis's tables and figures regenerated (HTML), from what the
affordance and concept services answer over the bus."""

from __future__ import annotations


def register(sub):
    parser = sub.add_parser("report", help="regenerate the thesis's tables and figures (HTML)")
    parser.add_argument("-o", "--output", help="folder (default: <data dir>/report)")
    return parser


def run(ctx, args) -> int:
    from afford.report.build import cmd_report

    return cmd_report(ctx.session, ctx.config, args.output)
