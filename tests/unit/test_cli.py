"""The ``afford`` command line itself, run as a user runs it (a real subprocess)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def test_output_into_a_closed_pipe_ends_quietly():
    # `afford ports | head -1`: head exits after one line; afford must not print a
    # BrokenPipeError traceback (it did)
    afford = Path(sys.executable).parent / "afford"  # the console script, as installed
    pipeline = f"{afford} ports | head -1"
    done = subprocess.run(["bash", "-c", pipeline], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0
    assert len(done.stdout.splitlines()) == 1
    assert "Traceback" not in done.stderr and "BrokenPipe" not in done.stderr, done.stderr
