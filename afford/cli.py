"""``afford``: bring the stack up and down, and watch and poke its ports (the YARP tools).

Stack: up [SERVICE...], down, status, logs [-f] SERVICE, run (the main job).
Experiment: collect [--full], export CSV/Parquet, learn (Table 4.1 + concepts), novel,
       report (HTML).
Bus:   list, ping SERVICE, wait SERVICE, read KEY, write KEY JSON, rpc KEY JSON|help, get KEY,
       ports, graph (services and keys), top (rates, latency, CPU per service),
       record KEYS -o FILE.mcap, replay FILE.mcap [--speed X] [--replace SERVICES],
       view -o FILE.rrd (a 3-D view for the Rerun viewer).
The router endpoint comes from ``--router`` or ``AFFORD_ROUTER`` (tcp/127.0.0.1:7447).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from afford import collect as collect_cli
from afford import demo, introspect, novel, report, stack, tools
from afford.launcher import LauncherConfig
from services.common.bus import alive_instances, close_session, open_session
from services.common.client import Client
from services.common.config import load_config


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="afford", description=__doc__.split("\n")[0])
    parser.add_argument("--router", help="Zenoh router endpoint (default: $AFFORD_ROUTER)")
    timed = argparse.ArgumentParser(add_help=False)
    timed.add_argument("--timeout", type=float, default=10.0, help="seconds to wait (default 10)")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    up = sub.add_parser("up", help="start the router and services from compose.yaml")
    up.add_argument("services", nargs="*", help="only these (and what they depend on)")
    up.add_argument("-f", "--file", help="compose file (default: compose.yaml)")
    up.add_argument("--foreground", action="store_true", help="stay attached; Ctrl-C stops")
    up.add_argument(
        "--workers",
        type=int,
        default=1,
        help="simulator workers (each with its own Kinect, "
        "calibration and perception: instances w1..wN; default 1, the unscaled instance)",
    )
    sub.add_parser("down", help="stop every service started by `afford up`")
    sub.add_parser("status", help="state of the services started by `afford up`")
    logs = sub.add_parser("logs", help="print a service's log")
    logs.add_argument("service")
    logs.add_argument("-f", "--follow", action="store_true")
    run = sub.add_parser(
        "run", help="the main job: bring the stack up, show its health, take it down"
    )
    run.add_argument("-f", "--file", help="compose file (default: compose.yaml)")
    run.add_argument("--full", action="store_true", help="collect the thesis-size set")
    run.add_argument("--workers", type=int, default=1, help="simulator workers (default 1)")

    sub.add_parser(
        "list", parents=[timed], help="live services and instances (like `yarp name list`)"
    )
    ping = sub.add_parser(
        "ping", parents=[timed], help="round trips to SERVICE[/INSTANCE]'s RPC port"
    )
    ping.add_argument("service")
    ping.add_argument("-n", "--count", type=int, default=3)
    ping.add_argument("--rate", action="store_true", help="ping flat out for 3 s, print the rate")
    wait = sub.add_parser(
        "wait", parents=[timed], help="wait for SERVICE[/INSTANCE]'s liveliness token"
    )
    wait.add_argument("service")
    read = sub.add_parser(
        "read", parents=[timed], help="print messages on KEY as one-line JSON (like `yarp read`)"
    )
    read.add_argument("key")
    read.add_argument("--envelope", action="store_true", help="show headers (seq, time, drops)")
    read.add_argument("-n", "--count", type=int, help="stop after N messages")
    write = sub.add_parser(
        "write", parents=[timed], help="publish one JSON message on KEY (like `yarp write`)"
    )
    write.add_argument("key")
    write.add_argument("json")
    rpc = sub.add_parser(
        "rpc", parents=[timed], help="send one request to an RPC port (like `yarp rpc`)"
    )
    rpc.add_argument("key")
    rpc.add_argument("json", help="request map as JSON, or `help`")
    collect = sub.add_parser("collect", parents=[timed], help="run the experiment into the store")
    collect.add_argument("--run", help="run name (default: seed<N>-quick or -full)")
    collect.add_argument("--seed", type=int, default=0)
    collect.add_argument("--objects", type=int, default=2, help="quick preset: first N objects")
    collect.add_argument("--placements", type=int, default=1, help="quick preset: per object")
    collect.add_argument("--full", action="store_true", help="the thesis-size set (413 x 6)")
    collect.add_argument("--frames", type=int, default=2, help="Kinect frames per snapshot")
    export = sub.add_parser("export", help="write a run of the store to CSV or Parquet")
    export.add_argument("output", help="file name; .parquet writes Parquet, else CSV")
    export.add_argument("--run", help="run name (default: the newest)")
    learn = sub.add_parser(
        "learn", help="train and evaluate the affordance predictors, then learn the concepts"
    )
    learn.add_argument("--run", default="", help="run name (default: the newest)")
    learn.add_argument("--seeds", type=int, default=3, help="fold/SOM seeds (default 3)")
    sub.add_parser("novel", help="classify objects the models never saw (Tables 4.7, 4.9)")
    ask = sub.add_parser(
        "ask",
        parents=[timed],
        help="ask the robot a question or give it a "
        'command in English: afford ask "what is object 1?"',
    )
    ask.add_argument("text", nargs="+")
    demo = sub.add_parser(
        "demo",
        help="Fig. 4.3 planned and executed with each distance; "
        "--goals N: success rates over N random goals",
    )
    demo.add_argument("--goals", type=int, default=0)
    demo.add_argument("--seed", type=int, default=0)
    report = sub.add_parser("report", help="regenerate the thesis's tables and figures (HTML)")
    report.add_argument("-o", "--output", help="folder (default: <data dir>/report)")
    report.add_argument(
        "--models",
        action="append",
        help="a folder of result files (repeat for each host's; default: <data dir>/models)",
    )
    get = sub.add_parser(
        "get", parents=[timed], help="print what a queryable serves (latched state)"
    )
    get.add_argument("key")
    sub.add_parser("ports", help="every port with its message types, from bus_schema")
    record = sub.add_parser("record", help="write bus traffic on KEYS to an MCAP file")
    record.add_argument("keys", nargs="+", help="key expressions (wildcards allowed)")
    record.add_argument("-o", "--output", type=Path, required=True, help="the .mcap file")
    record.add_argument("--duration", type=float, default=0.0, help="seconds (0: until Ctrl-C)")
    record.add_argument("-n", "--count", type=int, default=0, help="messages (0: no limit)")
    replay = sub.add_parser("replay", help="republish an MCAP recording on its keys")
    replay.add_argument("file", type=Path)
    replay.add_argument("--speed", type=float, default=1.0, help="2: twice as fast; 0: at once")
    replay.add_argument(
        "--replace", help="play only these services' ports, e.g. simulator,kinect (default: all)"
    )
    view = sub.add_parser("view", help="a 3-D view (cloud, boxes, hands) saved for Rerun")
    view.add_argument("-o", "--output", type=Path, default=Path("view.rrd"))
    view.add_argument("--duration", type=float, default=10.0, help="seconds (0: until Ctrl-C)")
    view.add_argument("--frames", type=int, default=0, help="point clouds (0: no limit)")
    graph = sub.add_parser("graph", help="live services and the keys between them (Mermaid)")
    graph.add_argument("-o", "--output", type=Path, help="write to a file (.html: a web page)")
    top = sub.add_parser(
        "top", parents=[timed], help="per service: CPU, memory, message rates, RPC latency"
    )
    top.add_argument("--interval", type=float, default=2.0, help="seconds between rows")
    top.add_argument("-n", "--count", type=int, default=0, help="tables to print (0: forever)")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.router:
        os.environ["AFFORD_ROUTER"] = args.router
        os.environ.setdefault("AFFORD_ROUTER_LISTEN", args.router)
    try:
        config = load_config(LauncherConfig, "launcher")
    except ValueError as exc:
        print(f"afford: {exc}", file=sys.stderr)
        return 2
    try:
        return dispatch(args, config)
    except BrokenPipeError:  # the reader went away (`afford rpc ... | head`): stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # so the interpreter's last flush is quiet too
        return 141  # what a shell reports for SIGPIPE


def dispatch(args: argparse.Namespace, config: LauncherConfig) -> int:
    if args.command == "up":
        return stack.cmd_up(config, _compose(args), args.services, args.foreground, args.workers)
    if args.command == "down":
        return stack.cmd_down(config)
    if args.command == "status":
        return stack.cmd_status(config)
    if args.command == "logs":
        return stack.cmd_logs(config, args.service, args.follow)
    if args.command == "run":
        code = stack.cmd_up(config, _compose(args), [], foreground=False, workers=args.workers)
        try:
            if code == 0:
                code = stack.cmd_status(config)
            if code == 0:
                code = _run_steps(config, args.full)
        except Exception as exc:  # a failed step still takes the stack down
            print(f"afford run: {type(exc).__name__}: {exc}", file=sys.stderr)
            code = 1
        finally:
            code = max(code, stack.cmd_down(config))
        return code
    if args.command == "ports":
        return tools.cmd_ports(config.robot)
    return with_session(args, config)


def _run_steps(config: LauncherConfig, full: bool) -> int:
    """The main job's steps on the running stack: collect the experiment (each worker is
    calibrated first), train and evaluate the affordance predictors, learn the concepts,
    classify the novel objects, and write the report; with no perception in the stack,
    only calibrate the Kinect."""
    session = open_session(config.router)
    try:
        services = {service for service, _ in alive_instances(session, config.robot)}
        if {"simulator", "perception"} <= services:
            preset = argparse.Namespace(
                run=None, seed=0, objects=8, placements=2, full=full, frames=1
            )
            code = collect_cli.cmd_collect(session, config, preset)
            if code == 0 and "affordance" in services:
                code = collect_cli.cmd_learn(session, config)
            if code == 0 and "concept" in services:
                code = novel.cmd_novel(session, config)
            if code == 0:
                code = report.cmd_report(session, config, argparse.Namespace(output=None))
            return code
        if "calibration" in services:
            print("calibrating the Kinect against the robot's LED markers ...")
            reply = Client(session, config.robot).calibration.calibrate(timeout=120)
            print(f"calibrated: rms {1000 * reply.rms:.1f} mm from {reply.markers} markers")
            return 0
        return 0
    finally:
        close_session(session, config.close_timeout)


def _compose(args: argparse.Namespace):
    return args.file or stack.default_compose()


def with_session(args: argparse.Namespace, config: LauncherConfig) -> int:
    """Bus tools: open a client session, run the tool, close the session."""
    try:
        session = open_session(config.router)
    except Exception as exc:
        print(f"afford: {exc}", file=sys.stderr)
        return 1
    try:
        if args.command == "list":
            return tools.cmd_list(session, config.robot)
        if args.command == "ping":
            return tools.cmd_ping(
                session, config.robot, args.service, args.count, args.rate, args.timeout
            )
        if args.command == "wait":
            return tools.cmd_wait(session, config.robot, args.service, args.timeout)
        if args.command == "read":
            return tools.cmd_read(session, args.key, args.envelope, args.count)
        if args.command == "write":
            return tools.cmd_write(session, args.key, args.json, source=f"cli/{os.getpid()}")
        if args.command == "export":
            return collect_cli.cmd_export(session, config, args)
        if args.command == "report":
            return report.cmd_report(session, config, args)
        if args.command == "collect":
            return collect_cli.cmd_collect(session, config, args)
        if args.command == "learn":
            return collect_cli.cmd_learn(session, config, args.run, args.seeds)
        if args.command == "novel":
            return novel.cmd_novel(session, config)
        if args.command == "demo":
            return demo.cmd_demo(session, config, args.goals, args.seed)
        if args.command == "ask":
            return tools.cmd_ask(session, config.robot, " ".join(args.text), args.timeout)
        if args.command == "get":
            return tools.cmd_get(session, args.key, args.timeout)
        if args.command == "record":
            from afford import record  # mcap: loaded only by the commands that use it

            return record.cmd_record(
                session,
                config.robot,
                config.router,
                args.keys,
                args.output,
                args.duration,
                args.count,
            )
        if args.command == "replay":
            from afford import record

            replace = set(args.replace.split(",")) if args.replace else None
            return record.cmd_replay(session, config.robot, args.file, args.speed, replace)
        if args.command == "view":
            from afford import view  # rerun and open3d: slow to import, only for this

            return view.cmd_view(session, config.robot, args.output, args.duration, args.frames)
        if args.command == "graph":
            return introspect.cmd_graph(session, config.robot, args.output)
        if args.command == "top":
            return introspect.cmd_top(
                session, config.robot, args.interval, args.count, args.timeout
            )
        if args.command == "rpc":
            return tools.cmd_rpc(session, args.key, args.json, args.timeout)
        raise AssertionError(f"unhandled command {args.command}")
    finally:
        close_session(session, config.close_timeout)


if __name__ == "__main__":
    sys.exit(main())
