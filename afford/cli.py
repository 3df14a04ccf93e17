# PYTHON_ARGCOMPLETE_OK  (argcomplete's global completion finds the marker here)
"""``afford``: bring the stack up and down, and watch and poke its ports (the YARP tools).

Stack: up [SERVICE...], down, status, restart SERVICE, logs [SERVICE...] [--tail N] [-f],
       run (the main job).
Experiment: collect [--full], export CSV/Parquet, learn (Table 4.1 + concepts), novel,
       report (HTML).
Bus:   list, ping SERVICE, wait SERVICE, read KEY [--field PATH], write KEY JSON [--rate HZ],
       hz KEY, rpc KEY JSON|help, get KEY, ports, graph (services and keys), top (rates,
       latency, CPU per service), record KEYS -o FILE.mcap, bag info FILE.mcap,
       replay FILE.mcap [--speed X] [--keys ...] [--start S] [--loop] [--replace SERVICES],
       view -o FILE.rrd (a 3-D view for the Rerun viewer).
Shell: completion bash|zsh|fish (tab completion), --version.
The router endpoint comes from ``--router`` or ``AFFORD_ROUTER`` (tcp/127.0.0.1:7447).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from afford import collect as collect_cli
from afford import commands, demo, demo_tools, introspect, novel, report, stack, tools
from afford.launcher import LauncherConfig
from services.common.bus import close_session, open_session
from services.common.config import load_config


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="afford", description=__doc__.split("\n")[0])
    parser.add_argument("--router", help="Zenoh router endpoint (default: $AFFORD_ROUTER)")
    parser.add_argument(
        "--version", action=commands.Version, help="the package version, commit and Python; exit"
    )
    timed = argparse.ArgumentParser(add_help=False)
    timed.add_argument("--timeout", type=float, default=10.0, help="seconds to wait (default 10)")
    listing = argparse.ArgumentParser(add_help=False)
    listing.add_argument("--json", action="store_true", help="one JSON document, for scripts")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def local(name: str, func, **kw) -> argparse.ArgumentParser:
        command = sub.add_parser(name, **kw)
        command.set_defaults(func=func, bus=False)
        return command

    def on_bus(name: str, func, **kw) -> argparse.ArgumentParser:
        command = sub.add_parser(name, **kw)
        command.set_defaults(func=func, bus=True)
        return command

    # --- the stack -----------------------------------------------------------------------
    up = local("up", commands.up, help="start the router and services from compose.yaml")
    up.add_argument(
        "services", nargs="*", help="only these (and what they depend on)"
    ).completer = commands.service_names
    up.add_argument("-f", "--file", help="compose file (default: compose.yaml)")
    up.add_argument("--foreground", action="store_true", help="stay attached; Ctrl-C stops")
    up.add_argument(
        "--workers",
        type=int,
        default=1,
        help="simulator workers (each with its own Kinect, "
        "calibration and perception: instances w1..wN; default 1, the unscaled instance)",
    )
    local("down", lambda a, c: stack.cmd_down(c), help="stop every service `afford up` started")
    local(
        "status",
        lambda a, c: stack.cmd_status(c, a.json),
        parents=[listing],
        help="state of the services started by `afford up`",
    )
    restart = local(
        "restart",
        lambda a, c: stack.cmd_restart(c, a.service, a.timeout),
        help="stop one service of the stack and start it again (a new pid)",
    )
    restart.add_argument("service").completer = commands.service_names
    restart.add_argument("--timeout", type=float, default=90.0, help="seconds (default 90)")
    logs = local(
        "logs",
        lambda a, c: stack.cmd_logs(c, a.services, a.follow, a.tail),
        help="print services' logs (every service's when none is named)",
    )
    logs.add_argument("services", nargs="*").completer = commands.service_names
    logs.add_argument("-f", "--follow", action="store_true", help="keep printing new lines")
    logs.add_argument("-n", "--tail", type=int, help="only the last N lines of each")
    run = local(
        "run", commands.run, help="the main job: bring the stack up, show its health, take it down"
    )
    run.add_argument("-f", "--file", help="compose file (default: compose.yaml)")
    size = run.add_mutually_exclusive_group()
    size.add_argument(
        "--quick",
        action="store_true",
        help="the quick preset (8 objects x 2 placements x 6 behaviors) instead of the "
        "thesis-size set (413 x 6, the default)",
    )
    size.add_argument("--full", action="store_true", help="the thesis-size set (the default)")
    run.add_argument(
        "--uniform",
        action="store_true",
        help="also collect the set again on placements drawn uniformly over the table (no "
        "margins) and put its Table 4.1 in the report (about 7 more minutes at full size)",
    )
    run.add_argument(
        "--workers",
        type=int,
        help="simulator workers (default: 2 for the thesis-size set on a machine with 2 or "
        "more cores, else 1)",
    )
    swarm = local(
        "swarm",
        commands.swarm,
        help="compose.yaml as a stack file for `docker stack deploy` on a swarm",
    )
    swarm.add_argument("-f", "--file", help="compose file (default: compose.yaml)")
    swarm.add_argument("--workers", type=int, default=1, help="replicas of each worker service")
    swarm.add_argument("-o", "--output", help="write the stack file here (default: stdout)")
    local(
        "ports",
        lambda a, c: tools.cmd_ports(c.robot, a.json),
        parents=[listing],
        help="every port with its message types, from bus_schema",
    )
    completion = local(
        "completion",
        commands.completion,
        help='print the shell\'s tab-completion script: eval "$(afford completion bash)"',
    )
    completion.add_argument("shell", nargs="?", default="bash", choices=["bash", "zsh", "fish"])
    bag = sub.add_parser("bag", help="what a recording holds (bag info FILE.mcap)")
    bag_sub = bag.add_subparsers(dest="bag_command", required=True, metavar="COMMAND")
    bag_info = bag_sub.add_parser(
        "info", parents=[listing], help="keys, counts, rates, duration and manifest"
    )
    bag_info.add_argument("file", type=Path)
    bag_info.set_defaults(func=commands.bag_info, bus=False)

    # --- the bus tools -------------------------------------------------------------------
    on_bus(
        "list",
        lambda a, c, s: tools.cmd_list(s, c.robot, a.json),
        parents=[timed, listing],
        help="live services and instances (like `yarp name list`)",
    )
    ping = on_bus(
        "ping",
        lambda a, c, s: tools.cmd_ping(s, c.robot, a.service, a.count, a.rate, a.timeout),
        parents=[timed],
        help="round trips to SERVICE[/INSTANCE]'s RPC port",
    )
    ping.add_argument("service").completer = commands.service_names
    ping.add_argument("-n", "--count", type=int, default=3)
    ping.add_argument("--rate", action="store_true", help="ping flat out for 3 s, print the rate")
    wait = on_bus(
        "wait",
        lambda a, c, s: tools.cmd_wait(s, c.robot, a.service, a.timeout),
        parents=[timed],
        help="wait for SERVICE[/INSTANCE]'s liveliness token",
    )
    wait.add_argument("service").completer = commands.service_names
    read = on_bus(
        "read",
        lambda a, c, s: tools.cmd_read(s, a.key, a.envelope, a.count, a.field),
        parents=[timed],
        help="print messages on KEY as one-line JSON (like `yarp read`, `ros2 topic echo`)",
    )
    read.add_argument("key").completer = commands.key_names
    read.add_argument("--envelope", action="store_true", help="show headers (seq, time, drops)")
    read.add_argument("-n", "--count", type=int, help="stop after N messages")
    read.add_argument("--field", default="", help="only this field, a dotted path: header.seq")
    write = on_bus(
        "write",
        lambda a, c, s: tools.cmd_write(s, a.key, a.json, f"cli/{os.getpid()}", a.rate, a.count),
        parents=[timed],
        help="publish a JSON message on KEY, once or at a rate (like `yarp write`)",
    )
    write.add_argument("key").completer = commands.key_names
    write.add_argument("json")
    write.add_argument("--rate", type=float, default=0.0, help="Hz (default: once)")
    write.add_argument(
        "-n", "--count", type=int, default=0, help="messages at --rate (0: until Ctrl-C)"
    )
    hz = on_bus(
        "hz",
        lambda a, c, s: commands.hz(a, s),
        parents=[timed, listing],
        help="the rate of KEY's messages, their jitter and losses (like `ros2 topic hz`)",
    )
    hz.add_argument("key").completer = commands.key_names
    hz.add_argument("--window", type=int, default=100, help="latest arrivals used (100)")
    hz.add_argument("-n", "--count", type=int, default=0, help="reports (0: until Ctrl-C)")
    hz.add_argument("--interval", type=float, default=1.0, help="seconds between reports")
    rpc = on_bus(
        "rpc",
        lambda a, c, s: tools.cmd_rpc(s, a.key, a.json, a.timeout),
        parents=[timed],
        help="send one request to an RPC port (like `yarp rpc`)",
    )
    rpc.add_argument("key").completer = commands.key_names
    rpc.add_argument("json", help="request map as JSON, or `help`")
    get = on_bus(
        "get",
        lambda a, c, s: tools.cmd_get(s, a.key, a.timeout),
        parents=[timed],
        help="print what a queryable serves (latched state)",
    )
    get.add_argument("key").completer = commands.key_names
    record = on_bus("record", commands.record, help="write bus traffic on KEYS to an MCAP file")
    record.add_argument(
        "keys", nargs="+", help="key expressions (wildcards allowed)"
    ).completer = commands.key_names
    record.add_argument("-o", "--output", type=Path, required=True, help="the .mcap file")
    record.add_argument("--duration", type=float, default=0.0, help="seconds (0: until Ctrl-C)")
    record.add_argument("-n", "--count", type=int, default=0, help="messages (0: no limit)")
    replay = on_bus("replay", commands.replay, help="republish an MCAP recording on its keys")
    replay.add_argument("file", type=Path)
    replay.add_argument("--speed", type=float, default=1.0, help="2: twice as fast; 0: at once")
    replay.add_argument(
        "--replace", help="play only these services' ports, e.g. simulator,kinect (default: all)"
    )
    replay.add_argument(
        "--keys", nargs="+", help="only keys matching these expressions"
    ).completer = commands.key_names
    replay.add_argument("--start", type=float, default=0.0, help="from S seconds in")
    replay.add_argument("--loop", action="store_true", help="from the start again, until Ctrl-C")
    view = on_bus("view", commands.view, help="a 3-D view (cloud, boxes, hands) saved for Rerun")
    view.add_argument("-o", "--output", type=Path, default=Path("view.rrd"))
    view.add_argument("--duration", type=float, default=10.0, help="seconds (0: until Ctrl-C)")
    view.add_argument("--frames", type=int, default=0, help="point clouds (0: no limit)")
    graph = on_bus(
        "graph",
        lambda a, c, s: introspect.cmd_graph(s, c.robot, a.output),
        help="live services and the keys between them (Mermaid)",
    )
    graph.add_argument("-o", "--output", type=Path, help="write to a file (.html: a web page)")
    top = on_bus(
        "top",
        lambda a, c, s: introspect.cmd_top(s, c.robot, a.interval, a.count, a.timeout),
        parents=[timed],
        help="per service: CPU, memory, message rates, RPC latency",
    )
    top.add_argument("--interval", type=float, default=2.0, help="seconds between rows")
    top.add_argument("-n", "--count", type=int, default=0, help="tables to print (0: forever)")

    # --- the experiment ------------------------------------------------------------------
    collect = on_bus(
        "collect",
        lambda a, c, s: collect_cli.cmd_collect(s, c, a),
        parents=[timed],
        help="run the experiment into the store",
    )
    collect.add_argument("--run", help="run name (default: seed<N>-quick or -full)")
    collect.add_argument("--seed", type=int, default=0)
    collect.add_argument("--objects", type=int, default=2, help="quick preset: first N objects")
    collect.add_argument("--placements", type=int, default=1, help="quick preset: per object")
    collect.add_argument("--full", action="store_true", help="the thesis-size set (413 x 6)")
    collect.add_argument(
        "--uniform",
        action="store_true",
        help="placements drawn uniformly over the table in front of the robot, no margins "
        "(run <run>-uniform; with --full: Table 4.1 without the margins)",
    )
    collect.add_argument(
        "--frames", type=int, default=1, help="Kinect frames per snapshot (averaged; default 1)"
    )
    collect.add_argument(
        "--tools",
        action="store_true",
        help="the tool pushes (run <run>-tools): each placement x 3 pushes with a held tool "
        "(--full: 3 placements of each object)",
    )
    collect.add_argument(
        "--tool", action="append", help="with --tools: this tool only (repeat; default: all)"
    )
    collect.add_argument(
        "--tool-placements",
        type=int,
        metavar="K",
        help="with --tools --full: the first K placements of each object (default 3)",
    )
    collect.add_argument(
        "--profile",
        type=Path,
        metavar="FILE.json",
        help="write where the time went (every service's stages, the client's calls)",
    )
    export = on_bus(
        "export",
        lambda a, c, s: collect_cli.cmd_export(s, c, a),
        help="write a run of the store to CSV or Parquet",
    )
    export.add_argument("output", help="file name; .parquet writes Parquet, else CSV")
    export.add_argument("--run", help="run name (default: the newest)")
    learn = on_bus(
        "learn",
        lambda a, c, s: collect_cli.cmd_learn(s, c, a.run, a.seeds),
        help="train and evaluate the affordance predictors, then learn the concepts",
    )
    learn.add_argument("--run", default="", help="run name (default: the newest)")
    learn.add_argument("--seeds", type=int, default=3, help="fold/SOM seeds (default 3)")
    evaluate = on_bus(
        "evaluate",
        lambda a, c, s: collect_cli.cmd_evaluate(s, c, a.run, a.seeds),
        help="Table 4.1 of a run (e.g. seed0-full-uniform), the served predictor untouched",
    )
    evaluate.add_argument("--run", required=True, help="run name")
    evaluate.add_argument("--seeds", type=int, default=3, help="fold seeds (default 3)")
    on_bus(
        "novel",
        lambda a, c, s: novel.cmd_novel(s, c),
        help="classify objects the models never saw (Tables 4.7, 4.9)",
    )
    ask = on_bus(
        "ask",
        lambda a, c, s: tools.cmd_ask(s, c.robot, " ".join(a.text), a.timeout),
        parents=[timed],
        help='ask the robot a question or give it a command in English: afford ask "what is '
        'object 1?"',
    )
    ask.add_argument("text", nargs="+")
    on_bus(
        "console",
        lambda a, c, s: tools.cmd_console(s, c.robot, a.json, a.timeout),
        parents=[timed, listing],
        help="print the URL of the browser console (the page that shows what the robot sees "
        "and talks with it)",
    )
    demo_cmd = on_bus(
        "demo",
        lambda a, c, s: (
            demo_tools.cmd_demo_tools(s, c, a.tools, a.seed)
            if a.tools
            else demo.cmd_demo(s, c, a.goals, a.seed)
        ),
        help="Fig. 4.3 planned and executed with each distance; "
        "--goals N: success rates over N random goals",
    )
    demo_cmd.add_argument("--goals", type=int, default=0)
    demo_cmd.add_argument(
        "--tools",
        type=int,
        default=0,
        metavar="N",
        help="N far objects to move left or right: the hand only, then with the pole offered",
    )
    demo_cmd.add_argument("--seed", type=int, default=0)
    report_cmd = on_bus(
        "report",
        lambda a, c, s: report.cmd_report(s, c, a),
        help="regenerate the thesis's tables and figures (HTML)",
    )
    report_cmd.add_argument("-o", "--output", help="folder (default: <data dir>/report)")
    report_cmd.add_argument(
        "--models",
        action="append",
        help="a folder of result files (repeat for each host's; default: <data dir>/models)",
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    if "_ARGCOMPLETE" in os.environ:  # the shell asks for completions: answer and exit
        import argcomplete

        argcomplete.autocomplete(parser)
    args = parser.parse_args(argv)
    if args.router:
        os.environ["AFFORD_ROUTER"] = args.router
        os.environ.setdefault("AFFORD_ROUTER_LISTEN", args.router)
    try:
        config = load_config(LauncherConfig, "launcher")
    except ValueError as exc:
        print(f"afford: {exc}", file=sys.stderr)
        return 2
    try:
        if not args.bus:
            return args.func(args, config)
        return with_session(args, config)
    except BrokenPipeError:  # the reader went away (`afford rpc ... | head`): stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # so the interpreter's last flush is quiet too
        return 141  # what a shell reports for SIGPIPE


def with_session(args: argparse.Namespace, config: LauncherConfig) -> int:
    """Bus tools: open a client session, run the tool, close the session."""
    try:
        session = open_session(config.router, shm=False)  # a command: see base_config
    except Exception as exc:
        print(f"afford: {exc}", file=sys.stderr)
        return 1
    try:
        return args.func(args, config, session)
    finally:
        close_session(session, config.close_timeout)


if __name__ == "__main__":
    sys.exit(main())
