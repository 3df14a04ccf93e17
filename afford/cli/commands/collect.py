"""``afford collect``: run the experiment on the live workers into the store."""

from __future__ import annotations

from pathlib import Path

from afford.cli import common


def register(sub):
    parser = sub.add_parser(
        "collect", parents=[common.timed()], help="run the experiment into the store"
    )
    parser.add_argument("--run", help="run name (default: seed<N>-quick or -full)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--objects", type=int, default=2, help="quick preset: first N objects")
    parser.add_argument("--placements", type=int, default=1, help="quick preset: per object")
    parser.add_argument("--full", action="store_true", help="the thesis-size set (413 x 6)")
    parser.add_argument(
        "--uniform",
        action="store_true",
        help="placements drawn uniformly over the table in front of the robot, no margins "
        "(run <run>-uniform; with --full: Table 4.1 without the margins)",
    )
    parser.add_argument(
        "--frames", type=int, default=1, help="Kinect frames per snapshot (averaged; default 1)"
    )
    parser.add_argument(
        "--tools",
        action="store_true",
        help="the tool run (run <run>-tools): each placement x 3 pushes with a held stick and "
        "a pull with a held hook (--full: the uniform set's placements, about 12 of each "
        "object: 1,239 pushes and 413 pulls)",
    )
    parser.add_argument(
        "--tool",
        action="append",
        help="with --tools: this tool or hook only (repeat; default: every one)",
    )
    parser.add_argument(
        "--tool-placements",
        type=int,
        metavar="K",
        help="with --tools --full: the first K uniform placements of each object (default: all)",
    )
    parser.add_argument(
        "--engine",
        choices=common.ENGINES,
        help="refuse to start unless every worker's simulator runs this physics engine",
    )
    parser.add_argument(
        "--profile",
        type=Path,
        metavar="FILE.json",
        help="write where the time went (every service's stages, the client's calls)",
    )
    return parser


def run(ctx, args) -> int:
    from afford.experiment.collect import CollectSettings, cmd_collect

    settings = CollectSettings(
        run=args.run,
        seed=args.seed,
        objects=args.objects,
        placements=args.placements,
        full=args.full,
        uniform=args.uniform,
        frames=args.frames,
        tools=args.tools,
        tool=tuple(args.tool) if args.tool else None,
        tool_placements=args.tool_placements,
        profile=args.profile,
        engine=args.engine,
    )
    return cmd_collect(ctx.session, ctx.config, settings)
