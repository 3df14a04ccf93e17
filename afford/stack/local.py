"""``afford up / down / status / logs``: the local stack, run by the launcher in the background."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from afford.bus.verbs import console_url
from afford.stack.compose import load_compose, replicate, select
from afford.stack.launcher import LauncherConfig

REPO = Path(__file__).resolve().parents[1]


def default_compose() -> Path:
    """``AFFORD_COMPOSE``, else compose.yaml in the working folder, else the repository's."""
    env = os.environ.get("AFFORD_COMPOSE")
    if env:
        return Path(env)
    here = Path("compose.yaml")
    return here if here.exists() else REPO / "compose.yaml"


def read_state(config: LauncherConfig) -> dict | None:
    try:
        return json.loads((config.run_dir / "state.json").read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return None


def launcher_pid(config: LauncherConfig) -> int | None:
    """Pid of the running launcher, or None (a stale pid file is ignored)."""
    try:
        pid = int((config.run_dir / "launcher.pid").read_text())
    except (FileNotFoundError, ValueError):
        return None
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return None
    return pid


def launcher_env(config: LauncherConfig) -> dict[str, str]:
    """The launcher process's environment: this one's, with the router endpoint of
    ``config`` (which ``--router`` may have set) that it and every service it starts use."""
    env = dict(os.environ)
    env["AFFORD_ROUTER"] = config.router
    env.setdefault("AFFORD_ROUTER_LISTEN", config.router)
    return env


def cmd_up(
    config: LauncherConfig,
    compose: Path,
    services: list[str],
    foreground: bool,
    workers: int = 1,
) -> int:
    if launcher_pid(config) is not None:
        print(f"the stack is already up (launcher pid {launcher_pid(config)}); `afford down` first")
        return 1
    try:
        replicate(select(load_compose(compose), services), workers)
    except (OSError, ValueError) as exc:
        print(f"afford up: {exc}")
        return 2
    config.run_dir.mkdir(parents=True, exist_ok=True)
    (config.run_dir / "state.json").unlink(missing_ok=True)
    command = [sys.executable, "-m", "afford.stack.launcher", "--compose", str(compose)]
    command += ["--workers", str(workers), *services]
    env = launcher_env(config)
    if foreground:
        return subprocess.call(command, env=env)
    with open(config.run_dir / "launcher.log", "ab") as logfile:
        launcher = subprocess.Popen(
            command,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=logfile,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
    deadline = time.monotonic() + config.start_timeout * max(1, len(services) or 4) * workers + 10
    while time.monotonic() < deadline:
        state = read_state(config)
        if launcher.poll() is not None:
            print(f"the launcher exited with code {launcher.returncode}:")
            print_status(state)
            _print_failed_logs(config, state)
            return 1
        if (
            state
            and state["services"]
            and all(s["status"] == "up" for s in state["services"].values())
        ):
            print_status(state)
            if "console" in state["services"]:
                url = console_url(config.router, config.robot)
                print(f"console: {url}" if url else "console: up, but it did not answer")
            return 0
        time.sleep(0.1)
    print("timed out waiting for the stack to come up:")
    print_status(read_state(config))
    return 1


def _print_failed_logs(config: LauncherConfig, state: dict | None) -> None:
    for name, info in (state or {}).get("services", {}).items():
        if info["status"] == "failed":
            print(f"--- last lines of {name}'s log ({info['log']}):")
            print("\n".join(Path(info["log"]).read_text(errors="replace").splitlines()[-15:]))
    launcher_log = config.run_dir / "launcher.log"
    if launcher_log.exists():
        print("--- last lines of the launcher's log:")
        print("\n".join(launcher_log.read_text(errors="replace").splitlines()[-10:]))


def print_status(state: dict | None) -> None:
    if not state:
        print("no stack state (never started here, or `afford down` cleared it)")
        return
    print(f"{'service':<14} {'status':<11} {'pid':>7} {'restarts':>8} {'uptime':>8}  token")
    now = time.time()
    for name, info in state["services"].items():
        uptime = f"{now - info['started_at']:.0f}s" if info["status"] == "up" else "-"
        pid = info["pid"] if info["pid"] is not None else "-"
        status, restarts, token = info["status"], info["restarts"], info["token"]
        print(f"{name:<14} {status:<11} {pid:>7} {restarts:>8} {uptime:>8}  {token}")


def cmd_status(config: LauncherConfig, as_json: bool = False) -> int:
    state = read_state(config)
    pid = launcher_pid(config)
    if as_json:
        print(json.dumps({**(state or {}), "launcher_pid": pid, "router": config.router}))
    else:
        running = f"running, pid {pid}" if pid else "not running"
        print(f"launcher: {running}; router {config.router}")
        print_status(state)
    if pid is None or not state:
        return 1
    return 0 if all(s["status"] == "up" for s in state["services"].values()) else 1


def cmd_down(config: LauncherConfig) -> int:
    pid = launcher_pid(config)
    if pid is None:
        print("the stack is not up")
        return 0
    os.kill(pid, signal.SIGTERM)
    deadline = time.monotonic() + config.stop_timeout * 4 + 10
    while time.monotonic() < deadline:
        if launcher_pid(config) is None:
            print("stack stopped")
            print_status(read_state(config))
            return 0
        time.sleep(0.1)
    print(f"the launcher (pid {pid}) did not stop; killing it and its services")
    for info in (read_state(config) or {}).get("services", {}).values():
        if info["pid"]:
            try:
                os.killpg(info["pid"], signal.SIGKILL)
            except ProcessLookupError:
                continue
    os.kill(pid, signal.SIGKILL)
    return 1


def _log_files(config: LauncherConfig) -> dict[str, Path]:
    """Each service's log, by the name ``afford status`` shows, in start order."""
    folder = config.run_dir / "logs"
    state = read_state(config) or {}
    names = list(state.get("services", {}))
    names += sorted(p.stem for p in folder.glob("*.log") if p.stem not in names)
    return {n: folder / f"{n}.log" for n in names if (folder / f"{n}.log").exists()}


def _tail(path: Path, n: int | None) -> tuple[list[str], int]:
    """The last ``n`` lines of a file (all when None) and the offset after them."""
    with open(path, errors="replace") as handle:
        lines = handle.readlines()
        return (lines if n is None else lines[-n:] if n > 0 else []), handle.tell()


def cmd_logs(
    config: LauncherConfig, services: list[str], follow: bool, tail: int | None = None
) -> int:
    """Print services' logs (all of them when none is named), each line prefixed with its
    service when there are several (as ``docker compose logs`` does); ``tail``: only the
    last N lines of each; ``follow``: keep printing what is appended until Ctrl-C."""
    files = _log_files(config)
    if not files:
        print(f"no logs in {config.run_dir / 'logs'} (the stack was never started here?)")
        return 1
    unknown = [s for s in services if s not in files]
    if unknown:
        print(f"no log for {', '.join(unknown)}; logs: {', '.join(files)}", file=sys.stderr)
        return 1
    chosen = {name: files[name] for name in (services or files)}
    width = max(map(len, chosen)) if len(chosen) > 1 else 0
    offsets = {}
    for name, path in chosen.items():
        lines, offsets[name] = _tail(path, tail)
        for line in lines:
            sys.stdout.write(f"{name:<{width}} | {line}" if width else line)
    sys.stdout.flush()
    try:
        while follow:
            wrote = False
            for name, path in chosen.items():
                with open(path, errors="replace") as handle:
                    handle.seek(offsets[name])
                    for line in handle:
                        sys.stdout.write(f"{name:<{width}} | {line}" if width else line)
                        wrote = True
                    offsets[name] = handle.tell()
            sys.stdout.flush()
            if not wrote:
                time.sleep(0.2)
    except KeyboardInterrupt:
        return 0
    return 0


def cmd_restart(config: LauncherConfig, service: str, timeout: float) -> int:
    """Ask the launcher to restart one service (stop it gracefully, start it again, as
    ``docker compose restart`` does) and wait until it is up with a new pid."""
    state = read_state(config)
    if launcher_pid(config) is None or not state:
        print("the stack is not up (`afford up` first)", file=sys.stderr)
        return 1
    if service not in state["services"]:
        known = ", ".join(state["services"])
        print(f"no service {service!r} in the stack; services: {known}", file=sys.stderr)
        return 1
    old = state["services"][service]["pid"]
    requests = config.run_dir / "requests"
    requests.mkdir(exist_ok=True)
    (requests / f"{service}.restart").touch()
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        info = (read_state(config) or state)["services"][service]
        if info["status"] == "up" and info["pid"] not in (None, old):
            print(f"restarted {service}: pid {old} -> {info['pid']}")
            return 0
        if info["status"] == "failed":
            print(f"{service} failed to start again; `afford logs {service}`", file=sys.stderr)
            return 1
        time.sleep(0.1)
    print(f"{service} was not up again within {timeout:g} s", file=sys.stderr)
    return 1
