"""The ``afford`` commands that take more than a line of the parser: the main job, the
stack's start, the recording tools, the rate meter, tab completion and the version."""

from __future__ import annotations

import argparse
import os
import sys

from afford import collect as collect_cli
from afford import novel, report, stack
from afford.launcher import LauncherConfig
from bus_schema.affordance import UNIFORM_SUFFIX
from services.common.bus import alive_instances, close_session, open_session
from services.common.client import Client
from services.common.config import load_config


def version() -> str:
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed

    from afford.record import git_commit

    try:
        number = installed("afford")
    except PackageNotFoundError:
        number = "not installed"
    return f"afford {number} (commit {git_commit()[:12]}, Python {sys.version.split()[0]})"


class Version(argparse.Action):
    def __init__(self, option_strings, dest, **kw):
        super().__init__(option_strings, dest, nargs=0, **kw)

    def __call__(self, parser, namespace, values, option_string=None):
        print(version())
        parser.exit()


def service_names(prefix: str, parsed_args: argparse.Namespace, **_) -> list[str]:
    """Tab completion of service names: those of the running stack, else the compose
    file's."""
    config = load_config(LauncherConfig, "launcher")
    state = stack.read_state(config)
    if state:
        names = list(state["services"])
    else:
        from afford.compose import load_compose

        names = [spec.name for spec in load_compose(stack.default_compose())]
    return [n for n in names if n.startswith(prefix)]


def key_names(prefix: str, **_) -> list[str]:
    """Tab completion of keys: every port's key of the contract (robot icub)."""
    from bus_schema import registry

    found = set()
    for port in registry.all_ports():
        template = port.template.replace("{robot}", os.environ.get("AFFORD_ROBOT", "icub"))
        found.add(template.replace("[/{instance}]", ""))
    return sorted(k for k in found if k.startswith(prefix))


def up(args: argparse.Namespace, config: LauncherConfig) -> int:
    return stack.cmd_up(config, compose_file(args), args.services, args.foreground, args.workers)


def run_workers(args: argparse.Namespace) -> int:
    """The main job's workers: as asked, else 2 for the thesis-size set where the machine
    has the cores for them (two workers collect it 1.6x faster on 2 cores), else 1."""
    if args.workers is not None:
        return args.workers
    return 2 if not args.quick and (os.cpu_count() or 1) >= 2 else 1


def run(args: argparse.Namespace, config: LauncherConfig) -> int:
    workers = run_workers(args)
    if workers < 1:
        print(f"afford run: --workers must be at least 1, got {workers}", file=sys.stderr)
        return 2
    code = stack.cmd_up(config, compose_file(args), [], foreground=False, workers=workers)
    try:
        if code == 0:
            code = stack.cmd_status(config)
        if code == 0:
            code = run_steps(config, full=not args.quick, uniform=args.uniform)
    except Exception as exc:  # a failed step still takes the stack down
        print(f"afford run: {type(exc).__name__}: {exc}", file=sys.stderr)
        code = 1
    finally:
        code = max(code, stack.cmd_down(config))
    return code


def swarm(args: argparse.Namespace, config: LauncherConfig) -> int:
    from afford.swarm import cmd_swarm

    try:
        return cmd_swarm(compose_file(args), args.workers, args.output)
    except (ValueError, OSError) as exc:
        print(f"afford swarm: {exc}", file=sys.stderr)
        return 2


def completion(args: argparse.Namespace, config: LauncherConfig) -> int:
    import argcomplete

    print(argcomplete.shellcode(["afford"], shell=args.shell))
    return 0


def bag_info(args: argparse.Namespace, config: LauncherConfig) -> int:
    from afford.bag import cmd_bag_info  # mcap: loaded only by the commands that use it

    return cmd_bag_info(args.file, args.json)


def hz(args: argparse.Namespace, session) -> int:
    from afford.hz import cmd_hz

    if args.window < 2 or args.interval <= 0:
        print("afford hz: --window must be >= 2 and --interval > 0", file=sys.stderr)
        return 2
    return cmd_hz(
        session, args.key, args.window, args.count, args.interval, args.json, args.timeout
    )


def record(args: argparse.Namespace, config: LauncherConfig, session) -> int:
    from afford import record

    return record.cmd_record(
        session, config.robot, config.router, args.keys, args.output, args.duration, args.count
    )


def replay(args: argparse.Namespace, config: LauncherConfig, session) -> int:
    from afford import record

    replace = set(args.replace.split(",")) if args.replace else None
    return record.cmd_replay(
        session, config.robot, args.file, args.speed, replace, args.keys, args.start, args.loop
    )


def view(args: argparse.Namespace, config: LauncherConfig, session) -> int:
    from afford import view  # rerun and open3d: slow to import, only for this

    return view.cmd_view(session, config.robot, args.output, args.duration, args.frames)


def run_steps(config: LauncherConfig, full: bool = True, uniform: bool = False) -> int:
    """The main job's steps on the running stack: collect the experiment (each worker is
    calibrated first) and the tool pushes, train and evaluate the affordance predictors,
    learn the concepts, classify the novel objects, and write the report; with no
    perception in the stack, only calibrate the Kinect."""
    session = open_session(config.router, shm=False)  # a command: see base_config
    try:
        services = {service for service, _ in alive_instances(session, config.robot)}
        if {"simulator", "perception"} <= services:
            # one frame per snapshot: a second one (averaged) added nothing measurable to
            # Table 4.1 on the thesis-size run (96.1 % with one, 96.1 with two; by object
            # 88.1 and 88.2: docs/results.md) and cost a quarter of the collection's CPU
            preset = argparse.Namespace(
                run=None,
                seed=0,
                objects=8,
                placements=2,
                full=full,
                frames=1,
                profile=None,
            )
            code = collect_cli.cmd_collect(session, config, preset)
            if code == 0:  # the pushes with a held tool (thesis 5.1), their own run
                tools = argparse.Namespace(**{**vars(preset), "tools": True, "tool": None})
                code = collect_cli.cmd_collect(session, config, tools)
            if code == 0 and "affordance" in services:
                code = collect_cli.cmd_learn(session, config)
            if code == 0 and "concept" in services:
                code = novel.cmd_novel(session, config)
            if code == 0 and uniform:  # Table 4.1 without the placements' margins
                flat = argparse.Namespace(**{**vars(preset), "uniform": True})
                code = collect_cli.cmd_collect(session, config, flat)
                if code == 0 and "affordance" in services:
                    run = f"seed0-{'full' if full else 'quick'}{UNIFORM_SUFFIX}"
                    code = collect_cli.cmd_evaluate(session, config, run)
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


def compose_file(args: argparse.Namespace):
    return args.file or stack.default_compose()
