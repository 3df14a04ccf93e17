"""``afford learn``: train and evaluate the affordance predictors, learn the concepts."""

from __future__ import annotations


def register(sub):
    parser = sub.add_parser(
        "learn", help="train and evaluate the affordance predictors, then learn the concepts"
    )
    parser.add_argument("--run", default="", help="run name (default: the newest)")
    parser.add_argument("--seeds", type=int, default=3, help="fold/SOM seeds (default 3)")
    return parser


def run(ctx, args) -> int:
    from afford.experiment.learn import cmd_learn

    return cmd_learn(ctx.session, ctx.config, args.run, args.seeds)
