"""``afford graph``: live services and the keys between them (Mermaid)."""

from __future__ import annotations

from pathlib import Path


def register(sub):
    parser = sub.add_parser("graph", help="live services and the keys between them (Mermaid)")
    parser.add_argument("-o", "--output", type=Path, help="write to a file (.html: a web page)")
    return parser


def run(ctx, args) -> int:
    from afford.bus import introspect

    return introspect.cmd_graph(ctx.session, ctx.robot, args.output)
