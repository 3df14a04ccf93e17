"""``afford swarm``: compose.yaml as a stack file for ``docker stack deploy``."""

from __future__ import annotations

from afford.cli import common


def register(sub):
    parser = sub.add_parser(
        "swarm", help="compose.yaml as a stack file for `docker stack deploy` on a swarm"
    )
    parser.add_argument("-f", "--file", help="compose file (default: compose.yaml)")
    parser.add_argument("--workers", type=int, default=1, help="replicas of each worker service")
    parser.add_argument("-o", "--output", help="write the stack file here (default: stdout)")
    return parser


def run(ctx, args) -> int:
    from afford.stack.swarm import cmd_swarm

    try:
        return cmd_swarm(common.compose_file(args), args.workers, args.output)
    except (ValueError, OSError) as exc:
        return common.fail("swarm", str(exc))
