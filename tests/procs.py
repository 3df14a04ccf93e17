"""Real processes for tests: start in their own process group, stop with a deadline.

Each process's output goes to a file that is printed when a test fails, so a service that
crashed says why. Stopping sends SIGTERM, waits, then SIGKILLs the whole group.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from services import is_service_command
from services.common.starting import hold_stop_signals

REPO = Path(__file__).resolve().parents[1]


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def wait_tcp(port: int, timeout: float, alive=lambda: True) -> bool:
    """Whether 127.0.0.1:``port`` accepts within ``timeout`` s (False at once when
    ``alive()`` says the process that should listen has exited)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and alive():
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.2):
                return True
        except OSError:
            time.sleep(0.05)
    return False


class Proc:
    """One child process (``python -m module`` or any argv) with its output in a file."""

    def __init__(self, argv: list[str], env: dict[str, str] | None = None, name: str = ""):
        self.name = name or argv[-1]
        self.argv = argv
        self.output = tempfile.NamedTemporaryFile(
            prefix=f"{self.name}-", suffix=".log", delete=False
        )
        full_env = dict(os.environ)
        full_env["PYTHONPATH"] = str(REPO) + os.pathsep + full_env.get("PYTHONPATH", "")
        full_env.update(env or {})
        self.popen = subprocess.Popen(
            argv,
            cwd=REPO,
            env=full_env,
            stdin=subprocess.DEVNULL,
            stdout=self.output,
            stderr=subprocess.STDOUT,
            start_new_session=True,
            # a service's SIGTERM held until its handler is there: a stop at any moment
            preexec_fn=hold_stop_signals if is_service_command(argv) else None,
        )

    @classmethod
    def module(cls, module: str, env: dict[str, str] | None = None) -> Proc:
        return cls([sys.executable, "-m", module], env, name=module)

    @property
    def pid(self) -> int:
        return self.popen.pid

    def alive(self) -> bool:
        return self.popen.poll() is None

    def text(self) -> str:
        return Path(self.output.name).read_text(errors="replace")

    def terminate(self, timeout: float = 10.0) -> int:
        """SIGTERM, wait ``timeout`` s, then SIGKILL the group; return the exit code."""
        if self.popen.poll() is None:
            _killpg(self.pid, signal.SIGTERM)
            try:
                self.popen.wait(timeout)
            except subprocess.TimeoutExpired:
                _killpg(self.pid, signal.SIGKILL)
                self.popen.wait()
        _killpg(self.pid, signal.SIGKILL)  # anything the process left in its group
        return self.popen.returncode

    def discard(self) -> None:
        """Delete the output file (once the process is stopped and its output reported)."""
        self.output.close()
        Path(self.output.name).unlink(missing_ok=True)

    def report(self) -> str:
        return (
            f"--- output of {self.name} (pid {self.pid}, exit {self.popen.poll()}):\n{self.text()}"
        )


def _killpg(pid: int, sig: signal.Signals) -> None:
    try:
        os.killpg(pid, sig)
    except (ProcessLookupError, PermissionError):
        return
