"""``afford evaluate --run RUN``: Table 4.1 of a run, the served predictor untouched."""

from __future__ import annotations


def register(sub):
    parser = sub.add_parser(
        "evaluate",
        help="Table 4.1 of a run (e.g. seed0-full-uniform), the served predictor untouched",
    )
    parser.add_argument("--run", required=True, help="run name")
    parser.add_argument("--seeds", type=int, default=3, help="fold seeds (default 3)")
    return parser


def run(ctx, args) -> int:
    from afford.experiment.learn import cmd_evaluate

    return cmd_evaluate(ctx.session, ctx.config, args.run, args.seeds)
