"""``afford run``: the main job (bring the stack up, collect, learn, report, take it down)."""

from __future__ import annotations

from afford.cli import common


def register(sub):
    parser = sub.add_parser(
        "run", help="the main job: bring the stack up, collect, learn, report, take it down"
    )
    parser.add_argument("-f", "--file", help="compose file (default: compose.yaml)")
    parser.add_argument(
        "--engine",
        choices=common.ENGINES,
        help="the simulators' physics engine (AFFORD_ENGINE; default pybullet)",
    )
    size = parser.add_mutually_exclusive_group()
    size.add_argument(
        "--quick",
        action="store_true",
        help="the quick preset (8 objects x 2 placements x 6 behaviors) instead of the "
        "thesis-size set (413 x 6, the default)",
    )
    size.add_argument("--full", action="store_true", help="the thesis-size set (the default)")
    parser.add_argument(
        "--uniform",
        action="store_true",
        help="also collect the set again on placements drawn uniformly over the table (no "
        "margins) and put its Table 4.1 in the report (about 7 more minutes at full size)",
    )
    parser.add_argument(
        "--workers",
        type=int,
        help="simulator workers (default: 2 for the thesis-size set on a machine with 2 or "
        "more cores, else 1)",
    )
    return parser


def job(args):
    """The main job's settings from the options."""
    from afford.experiment.main_job import MainJob

    return MainJob.of(full=not args.quick, uniform=args.uniform, workers=args.workers)


def run(ctx, args) -> int:
    common.use_engine(args.engine)
    settings = job(args)
    if settings.workers < 1:
        return common.fail("run", f"--workers must be at least 1, got {settings.workers}")
    return settings.run(ctx.config, common.compose_file(args))
