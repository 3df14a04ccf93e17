"""``afford novel``: classify objects the models never saw (Tables 4.7, 4.9)."""

from __future__ import annotations


def register(sub):
    return sub.add_parser("novel", help="classify objects the models never saw (Tables 4.7, 4.9)")


def run(ctx, args) -> int:
    from afford.experiment import novel

    return novel.cmd_novel(ctx.session, ctx.config)
