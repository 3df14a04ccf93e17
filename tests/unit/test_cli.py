"""The ``afford`` command line itself, run as a user runs it (a real subprocess)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest


def test_output_into_a_closed_pipe_ends_quietly():
    # `afford ports | head -1`: head exits after one line; afford must not print a
    # BrokenPipeError traceback (it did)
    afford = Path(sys.executable).parent / "afford"  # the console script, as installed
    pipeline = f"{afford} ports | head -1"
    done = subprocess.run(["bash", "-c", pipeline], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0
    assert len(done.stdout.splitlines()) == 1
    assert "Traceback" not in done.stderr and "BrokenPipe" not in done.stderr, done.stderr


def test_progress_off_a_terminal_is_a_line_now_and_then_not_carriage_returns():
    import io

    from afford.experiment.progress import Reporter

    out = io.StringIO()  # not a terminal: a log file, CI
    bar = Reporter(500, "collect r", every=3600, stream=out)
    for done in range(1, 501):
        bar.update(done, f"{done / 10:.1f}/s")
    bar.close()
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue()
    assert lines == ["collect r: 1/500 0.1/s", "collect r: 500/500 50.0/s"]


def _complete(line: str, tmp_path: Path) -> list[str]:
    """What the shell's tab completion offers after ``line`` (argcomplete's protocol: the
    command line in COMP_LINE, the answer written to a file)."""
    import os

    out = tmp_path / "completions"
    env = dict(
        os.environ,
        _ARGCOMPLETE="1",
        COMP_LINE=line,
        COMP_POINT=str(len(line)),
        _ARGCOMPLETE_IFS=" ",
        _ARGCOMPLETE_STDOUT_FILENAME=str(out),
        AFFORD_DATA_DIR=str(tmp_path),  # no stack here: service names come from compose.yaml
    )
    afford = Path(sys.executable).parent / "afford"
    done = subprocess.run([str(afford)], env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    return out.read_text().split()


def test_tab_completion_offers_commands_services_and_keys(tmp_path):
    assert _complete("afford re", tmp_path) == ["restart", "read", "record", "replay", "report"]
    services = _complete("afford restart ", tmp_path)
    assert {"simulator", "kinect", "perception", "planner", "language"} <= set(services)
    assert "icub/kinect/depth" in _complete("afford hz icub/kinect/", tmp_path)
    script = subprocess.run(
        [sys.executable, "-m", "afford.cli", "completion", "bash"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert script.returncode == 0 and "complete " in script.stdout and "afford" in script.stdout


def test_version_names_the_package_and_the_commit():
    done = subprocess.run(
        [sys.executable, "-m", "afford.cli", "--version"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("afford 0.") and "commit " in done.stdout


def test_the_main_job_runs_the_thesis_size_set_by_default_on_two_workers(monkeypatch):
    """`afford run` collects the thesis-size set with 2 workers where there are 2 cores;
    `--quick` is the preset on one; `--workers` wins; --quick and --full exclude each other."""
    import pytest

    from afford.cli import build_parser
    from afford.cli.commands.run import job

    parser = build_parser()
    monkeypatch.setattr("os.cpu_count", lambda: 2)
    default = job(parser.parse_args(["run"]))
    assert default.full and default.workers == 2 and not default.uniform
    quick = job(parser.parse_args(["run", "--quick", "--uniform"]))
    assert (quick.full, quick.workers, quick.uniform) == (False, 1, True)
    assert job(parser.parse_args(["run", "--workers", "3"])).workers == 3
    monkeypatch.setattr("os.cpu_count", lambda: 1)
    assert job(parser.parse_args(["run"])).workers == 1
    with pytest.raises(SystemExit):
        parser.parse_args(["run", "--quick", "--full"])


def test_the_learn_summary_line_of_the_adverbs():
    """The learner's adverb figures, typed as the concept port sends them (learned or
    skipped, tagged), then summed up in the line ``afford learn`` prints."""
    import msgspec

    from afford.experiment.learn import adverb_summary
    from bus_schema.concept import (
        AdverbLearned,
        AdverbScore,
        AdverbSkipped,
        AdverbsLearned,
        Skipped,
    )

    score = AdverbScore
    learned = AdverbsLearned(behaviors={
        "push-left": {
            "near-far": AdverbLearned(n=317, counts={"near": 183, "far": 134}, chance=57.7,
                                      models={"A48": score(avg=70.4, by_object=63.2),
                                              "S": score(avg=75.4, by_object=66.0),
                                              "S-all": score(avg=72.2, by_object=66.6)}),
            "smoothly-jerkily": AdverbSkipped(n=317, counts={"smoothly": 317}, chance=100.0,
                                              why="0 examples"),
        },
        "pull": {},
    })  # fmt: skip
    skipped = learned.behaviors["push-left"]["smoothly-jerkily"]
    assert isinstance(skipped, AdverbSkipped) and skipped.why == "0 examples"
    wire = msgspec.msgpack.decode(msgspec.msgpack.encode(learned), type=AdverbsLearned | Skipped)
    assert wire == learned  # the tagged union comes back as it went
    assert adverb_summary(learned) == "push-left:near-far 75/72/58"
    assert adverb_summary(Skipped(why="no simulator answered")) == "no simulator answered"
    assert adverb_summary(AdverbsLearned(behaviors={"pull": {}})) == "none learned"


def test_the_tool_run_takes_the_tools_in_turn_and_chance_is_the_commonest_effect():
    from afford.experiment.collector import plan_tools
    from afford.experiment.learn import chance_line
    from bus_schema.sim import TOOL_BEHAVIORS, PlacementEntry

    placements = [
        PlacementEntry(name=n, index=0, x=-0.3, y=0.0, yaw=0.0, reachable=True)
        for n in ("ball-small", "box-cube")
    ]
    tasks = plan_tools(placements, ["cylinder-pole", "box-long"], seed=2)
    assert [(t.object, t.behavior, t.tool) for t in tasks[:4]] == [
        ("ball-small", TOOL_BEHAVIORS[0], "cylinder-pole"),
        ("ball-small", TOOL_BEHAVIORS[1], "box-long"),
        ("ball-small", TOOL_BEHAVIORS[2], "cylinder-pole"),
        ("box-cube", TOOL_BEHAVIORS[0], "box-long"),
    ]
    assert len({t.seed for t in tasks}) == len(tasks) == 6
    # the hooks pull, after the pushes, which stay as they were (their tools and seeds)
    both = plan_tools(placements, ["cylinder-pole", "box-long"], 2, ["hook-long", "hook-short"])
    assert both[:6] == tasks and len({t.seed for t in both}) == len(both) == 8
    assert [(t.object, t.behavior, t.tool) for t in both[6:]] == [
        ("ball-small", "tool-pull", "hook-long"), ("box-cube", "tool-pull", "hook-short"),
    ]  # fmt: skip
    assert [t.behavior for t in plan_tools(placements, [], 0, ["hook-long"])] == ["tool-pull"] * 2
    with pytest.raises(ValueError, match="at least one tool"):
        plan_tools(placements, [], seed=0)
    labels = {"tool-push-left": {"moved-left": 3, "no-change": 1}, "tool-push-right": {}}
    assert chance_line(labels) == "tool-push-left 75.0"


def test_every_command_is_a_module_with_register_and_run():
    """Each file of afford/cli/commands is a command of the parser, listed once in
    COMMANDS, with register(subparsers) and run(ctx, args); none takes an option that
    would hide the handler the parser keeps."""
    import inspect

    from afford.cli import build_parser
    from afford.cli.commands import COMMANDS, modules

    folder = Path(__file__).resolve().parents[2] / "afford" / "cli" / "commands"
    files = sorted(p.stem for p in folder.glob("*.py") if p.stem != "__init__")
    assert sorted(COMMANDS) == files and len(set(COMMANDS)) == len(COMMANDS)
    for module in modules():
        assert list(inspect.signature(module.register).parameters) == ["sub"], module
        assert list(inspect.signature(module.run).parameters) == ["ctx", "args"], module
    parser = build_parser()
    (sub,) = [a for a in parser._actions if a.dest == "command"]
    assert list(sub.choices) == list(COMMANDS)
    for name, command in sub.choices.items():
        assert all(a.dest != "handler" for a in command._actions), name
        assert command.get_default("handler").__module__ == f"afford.cli.commands.{name}"


def test_a_bus_command_without_a_router_says_so_and_a_local_one_needs_none():
    """The context opens the bus only for a command that talks on it: with no router there,
    `afford list` names the endpoint it could not reach (exit 1) and `afford ports`
    (the contract, read locally) works."""
    from tests.procs import free_port

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    argv = [sys.executable, "-m", "afford.cli", "--router", endpoint]
    down = subprocess.run([*argv, "list", "--timeout", "1"], capture_output=True, text=True,
                          timeout=60)  # fmt: skip
    assert down.returncode == 1 and f"cannot reach the Zenoh router at {endpoint}" in down.stderr
    ports = subprocess.run([*argv, "ports", "--json"], capture_output=True, text=True, timeout=60)
    assert ports.returncode == 0 and "icub/affordance/rpc" in ports.stdout, ports.stderr


def test_the_router_option_travels_in_the_context_and_to_the_launcher_not_in_os_environ(
    monkeypatch, capsys
):
    import dataclasses
    import os

    from afford import cli
    from afford.stack.launcher import LauncherConfig
    from afford.stack.local import launcher_env

    monkeypatch.delenv("AFFORD_ROUTER", raising=False)
    monkeypatch.delenv("AFFORD_ROUTER_LISTEN", raising=False)
    assert cli.main(["--router", "tcp/127.0.0.1:1", "ports", "--json"]) == 0
    assert "icub/affordance/rpc" in capsys.readouterr().out
    assert "AFFORD_ROUTER" not in os.environ and "AFFORD_ROUTER_LISTEN" not in os.environ
    config = dataclasses.replace(LauncherConfig(), router="tcp/127.0.0.1:1")
    env = launcher_env(config)
    assert env["AFFORD_ROUTER"] == env["AFFORD_ROUTER_LISTEN"] == "tcp/127.0.0.1:1"
