"""``afford completion SHELL``: the shell's tab-completion script."""

from __future__ import annotations


def register(sub):
    parser = sub.add_parser(
        "completion",
        help='print the shell\'s tab-completion script: eval "$(afford completion bash)"',
    )
    parser.add_argument("shell", nargs="?", default="bash", choices=["bash", "zsh", "fish"])
    return parser


def run(ctx, args) -> int:
    import argcomplete

    print(argcomplete.shellcode(["afford"], shell=args.shell))
    return 0
