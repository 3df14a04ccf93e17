"""``afford export FILE``: a run of the store as CSV or Parquet."""

from __future__ import annotations


def register(sub):
    parser = sub.add_parser("export", help="write a run of the store to CSV or Parquet")
    parser.add_argument("output", help="file name; .parquet writes Parquet, else CSV")
    parser.add_argument("--run", help="run name (default: the newest)")
    return parser


def run(ctx, args) -> int:
    from afford.experiment.collect import cmd_export

    return cmd_export(ctx.session, ctx.config, args.output, args.run or "")
