"""The local launcher: runs compose.yaml's services as local processes and keeps them up.

``python -m afford.stack.launcher`` (what ``afford up`` starts in the background) starts the
router first, then each service in dependency order, each in its own process group with
its log in the run folder, and waits for each one's liveliness token with a deadline.
A service that dies is restarted as its ``restart`` policy says (on-failure: a non-zero
exit or a signal), with exponential backoff and a limit. SIGTERM or SIGINT stops every
service in reverse order (SIGTERM, then SIGKILL after a deadline). The state of every
service is written to ``state.json`` in the run folder after each change.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import zenoh

from afford.stack.compose import ServiceSpec, load_compose, replicate, select
from bus_schema import keys
from services import is_service_command
from services.common.bus import close_session, open_session
from services.common.config import ServiceConfig, load_config
from services.common.starting import hold_stop_signals

log = logging.getLogger("afford.stack.launcher")

ROUTER = "router"


@dataclasses.dataclass(frozen=True)
class LauncherConfig(ServiceConfig):
    """start_timeout: seconds a service has to show its liveliness token;
    stop_timeout: seconds between SIGTERM and SIGKILL; max_restarts: restarts of one
    service before it is marked failed; backoff_initial/backoff_max: restart delays, s."""

    start_timeout: float = 30.0
    stop_timeout: float = 10.0
    max_restarts: int = 5
    backoff_initial: float = 0.5
    backoff_max: float = 8.0

    @property
    def run_dir(self) -> Path:
        return Path(self.data_dir) / "run"


@dataclasses.dataclass
class Proc:
    """What the launcher knows of one service process."""

    spec: ServiceSpec
    instance: str | None
    status: str = "pending"  # pending starting up restarting exited failed stopped
    pid: int | None = None
    restarts: int = 0
    exit_code: int | None = None
    started_at: float = 0.0
    retry_at: float = 0.0
    popen: subprocess.Popen | None = None

    @property
    def token(self) -> str:
        return keys.alive(self.spec.name, self.instance, os.environ.get("AFFORD_ROBOT", "icub"))


class Supervisor:
    def __init__(self, config: LauncherConfig, specs: list[ServiceSpec]):
        self.config = config
        self.procs = [
            Proc(s, s.instance or s.environment.get("AFFORD_INSTANCE") or None) for s in specs
        ]
        self.run_dir = config.run_dir
        (self.run_dir / "logs").mkdir(parents=True, exist_ok=True)
        self.stopping = threading.Event()
        self.session: zenoh.Session | None = None
        self.alive: set[str] = set()
        self._alive_lock = threading.Lock()

    # --- state file -------------------------------------------------------------------

    def write_state(self) -> None:
        state = {
            "launcher_pid": os.getpid(),
            "router": self.config.router,
            "updated": time.time(),
            "services": {
                p.spec.label: {
                    "status": p.status,
                    "pid": p.pid,
                    "restarts": p.restarts,
                    "exit_code": p.exit_code,
                    "started_at": p.started_at,
                    "token": p.token,
                    "log": str(self.log_path(p)),
                }
                for p in self.procs
            },
        }
        tmp = self.run_dir / "state.json.tmp"
        tmp.write_text(json.dumps(state, indent=1))
        tmp.replace(self.run_dir / "state.json")

    def log_path(self, proc: Proc) -> Path:
        return self.run_dir / "logs" / f"{proc.spec.label}.log"

    # --- processes --------------------------------------------------------------------

    def spawn(self, proc: Proc) -> None:
        command = [sys.executable if c in ("python", "python3") else c for c in proc.spec.command]
        env = dict(os.environ)
        env.update(proc.spec.environment)
        # The launcher's own endpoint and data folder win over compose's container values.
        env["AFFORD_ROUTER"] = self.config.router
        env["AFFORD_DATA_DIR"] = str(Path(self.config.data_dir).resolve())
        if proc.spec.name == ROUTER and "AFFORD_ROUTER_LISTEN" not in os.environ:
            env["AFFORD_ROUTER_LISTEN"] = self.config.router
        logfile = open(self.log_path(proc), "ab")
        logfile.write(f"--- start {time.strftime('%H:%M:%S')} {' '.join(command)}\n".encode())
        logfile.flush()
        proc.popen = subprocess.Popen(
            command,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=logfile,
            stderr=subprocess.STDOUT,
            start_new_session=True,  # own process group: signals reach its children too
            # a service's SIGTERM held until its handler is there: a stop at any moment
            preexec_fn=hold_stop_signals if is_service_command(command) else None,
        )
        logfile.close()
        proc.pid = proc.popen.pid
        proc.status = "starting"
        proc.exit_code = None
        proc.started_at = time.time()
        log.info("started %s (pid %d)", proc.spec.label, proc.pid)
        self.write_state()

    def stop_proc(self, proc: Proc) -> None:
        if proc.popen is None or proc.popen.poll() is not None:
            proc.status = "stopped" if proc.status != "failed" else proc.status
            return
        _signal_group(proc.popen.pid, signal.SIGTERM)
        try:
            proc.exit_code = proc.popen.wait(self.config.stop_timeout)
        except subprocess.TimeoutExpired:
            log.warning(
                "%s did not stop in %.0f s: SIGKILL", proc.spec.label, self.config.stop_timeout
            )
            _signal_group(proc.popen.pid, signal.SIGKILL)
            proc.exit_code = proc.popen.wait()
        proc.status = "stopped"
        log.info("stopped %s (exit %s)", proc.spec.label, proc.exit_code)

    # --- liveliness -------------------------------------------------------------------

    def connect(self) -> None:
        """Open the launcher's session to the router and follow liveliness tokens."""
        self.session = open_session(self.config.router, attempts=10)

        def on_token(sample: zenoh.Sample) -> None:
            with self._alive_lock:
                if sample.kind == zenoh.SampleKind.PUT:
                    self.alive.add(str(sample.key_expr))
                else:
                    self.alive.discard(str(sample.key_expr))

        robot = os.environ.get("AFFORD_ROBOT", "icub")
        self.session.liveliness().declare_subscriber(keys.alive_all(robot), on_token, history=True)

    def is_alive(self, proc: Proc) -> bool:
        with self._alive_lock:
            return proc.token in self.alive

    def wait_up(self, proc: Proc) -> bool:
        """Wait for ``proc``'s token; False if it died or the deadline passed."""
        deadline = time.monotonic() + self.config.start_timeout
        if proc.spec.name == ROUTER and self.session is None:
            while not _accepts(self.config.router):
                if proc.popen.poll() is not None or time.monotonic() > deadline:
                    return False
                if self.stopping.wait(0.05):
                    return False
            self.connect()
        while time.monotonic() < deadline and not self.stopping.is_set():
            if self.is_alive(proc):
                proc.status = "up"
                self.write_state()
                log.info("%s is up", proc.spec.label)
                return True
            if proc.popen.poll() is not None:
                return False
            time.sleep(0.05)
        return False

    # --- the loop ---------------------------------------------------------------------

    def start_all(self) -> bool:
        for proc in self.procs:
            if self.stopping.is_set():
                return False
            self.spawn(proc)
            if not self.wait_up(proc):
                if self.stopping.is_set():
                    return False
                log.error(
                    "%s did not come up within %.0f s", proc.spec.label, self.config.start_timeout
                )
                proc.status = "failed"
                proc.exit_code = proc.popen.poll()
                self.write_state()
                return False
        return True

    def watch(self) -> None:
        """Restart dead services by policy, and those ``afford restart`` asks for, until
        asked to stop."""
        while not self.stopping.wait(0.1):
            self._restart_requested()
            now = time.monotonic()
            changed = False
            for proc in self.procs:
                changed |= self._tick(proc, now)
            if changed:
                self.write_state()

    def _restart_requested(self) -> None:
        """``afford restart NAME`` leaves ``run/requests/NAME.restart``: stop that service
        gracefully and start it again (not counted as a failure restart)."""
        for request in sorted((self.run_dir / "requests").glob("*.restart")):
            request.unlink(missing_ok=True)
            proc = next((p for p in self.procs if p.spec.label == request.stem), None)
            if proc is None:
                log.warning("restart asked for %s: no such service", request.stem)
                continue
            log.info("restarting %s (asked for)", proc.spec.label)
            self.stop_proc(proc)
            deadline = time.monotonic() + self.config.stop_timeout
            while self.is_alive(proc) and time.monotonic() < deadline:  # the old token's
                time.sleep(0.05)  # going, so that the new process's is the one seen
            self.spawn(proc)

    def _tick(self, proc: Proc, now: float) -> bool:
        if proc.status == "restarting":
            if now >= proc.retry_at:
                self.spawn(proc)
            return False
        if proc.status == "starting" and self.is_alive(proc):
            proc.status = "up"
            log.info("%s is up again", proc.spec.label)
            return True
        if proc.popen is None or proc.status not in ("starting", "up"):
            return False
        code = proc.popen.poll()
        if code is None:
            return False
        proc.exit_code = code
        failed = code != 0
        policy = proc.spec.restart
        if policy == "always" or policy == "unless-stopped" or (policy == "on-failure" and failed):
            if proc.restarts >= self.config.max_restarts:
                log.error(
                    "%s exited %d; restart limit %d reached", proc.spec.label, code, proc.restarts
                )
                proc.status = "failed"
                return True
            delay = min(self.config.backoff_max, self.config.backoff_initial * 2**proc.restarts)
            proc.restarts += 1
            proc.status = "restarting"
            proc.retry_at = now + delay
            log.warning(
                "%s exited %d; restart %d in %.1f s", proc.spec.label, code, proc.restarts, delay
            )
        else:
            proc.status = "failed" if failed else "exited"
            log.info("%s exited %d", proc.spec.label, code)
        return True

    def shutdown(self) -> None:
        """Stop every service in reverse start order; the router last."""
        for proc in reversed(self.procs):
            if proc.spec.name != ROUTER:
                self.stop_proc(proc)
        if self.session is not None:
            close_session(self.session, self.config.close_timeout)
            self.session = None
        for proc in self.procs:
            if proc.spec.name == ROUTER:
                self.stop_proc(proc)
        self.write_state()

    def run(self) -> int:
        ok = False
        try:
            ok = self.start_all()
            if ok:
                self.watch()
        finally:
            self.shutdown()
        return 0 if ok else 1


def _signal_group(pid: int, sig: signal.Signals) -> None:
    try:
        os.killpg(pid, sig)
    except ProcessLookupError:
        return


def _accepts(endpoint: str) -> bool:
    """True when a TCP endpoint ``tcp/host:port`` accepts connections."""
    host, _, port = endpoint.split("/", 1)[-1].rpartition(":")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=0.2):
            return True
    except OSError:
        return False


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="afford.stack.launcher", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--compose", required=True)
    parser.add_argument("--workers", type=int, default=1, help="simulator workers")
    parser.add_argument("services", nargs="*")
    args = parser.parse_args(argv)
    config = load_config(LauncherConfig, "launcher")
    logging.basicConfig(
        level=getattr(logging, config.log_level.upper(), logging.INFO),
        format="%(asctime)s %(levelname)s launcher: %(message)s",
    )
    all_specs = load_compose(args.compose)
    wanted = select(all_specs, args.services + [ROUTER] if args.services else [])
    specs = sorted(wanted, key=lambda s: s.name != ROUTER)  # the router first, always
    specs = replicate(specs, args.workers)
    supervisor = Supervisor(config, specs)
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: supervisor.stopping.set())
    (config.run_dir / "launcher.pid").write_text(str(os.getpid()))
    try:
        return supervisor.run()
    finally:
        (config.run_dir / "launcher.pid").unlink(missing_ok=True)


if __name__ == "__main__":
    sys.exit(main())
