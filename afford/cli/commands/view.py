"""``afford view -o FILE.rrd``: a 3-D view (cloud, boxes, hands) for the Rerun viewer."""

from __future__ import annotations

from pathlib import Path


def register(sub):
    parser = sub.add_parser("view", help="a 3-D view (cloud, boxes, hands) saved for Rerun")
    parser.add_argument("-o", "--output", type=Path, default=Path("view.rrd"))
    parser.add_argument("--duration", type=float, default=10.0, help="seconds (0: until Ctrl-C)")
    parser.add_argument("--frames", type=int, default=0, help="point clouds (0: no limit)")
    return parser


def run(ctx, args) -> int:
    from afford.bus import view  # rerun and open3d: slow to import, only for this

    return view.cmd_view(ctx.session, ctx.robot, args.output, args.duration, args.frames)
