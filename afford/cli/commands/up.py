"""``afford up [SERVICE...]``: start the router and services of compose.yaml."""

from __future__ import annotations

from afford.cli import common


def register(sub):
    parser = sub.add_parser("up", help="start the router and services from compose.yaml")
    parser.add_argument(
        "services", nargs="*", help="only these (and what they depend on)"
    ).completer = common.service_names
    parser.add_argument("-f", "--file", help="compose file (default: compose.yaml)")
    parser.add_argument(
        "--engine",
        choices=common.ENGINES,
        help="the simulators' physics engine (AFFORD_ENGINE; default pybullet)",
    )
    parser.add_argument("--foreground", action="store_true", help="stay attached; Ctrl-C stops")
    parser.add_argument(
        "--workers",
        type=int,
        default=1,
        help="simulator workers (each with its own Kinect, "
        "calibration and perception: instances w1..wN; default 1, the unscaled instance)",
    )
    return parser


def run(ctx, args) -> int:
    common.use_engine(args.engine)
    from afford.stack import local

    return local.cmd_up(
        ctx.config, common.compose_file(args), args.services, args.foreground, args.workers
    )
