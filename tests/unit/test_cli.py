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


def test_progress_off_a_terminal_is_a_line_now_and_then_not_carriage_returns():
    import io

    from afford.progress import Reporter

    out = io.StringIO()  # not a terminal: a log file, CI
    bar = Reporter(500, "collect r", every=3600, stream=out)
    for done in range(1, 501):
        bar.update(done, f"{done / 10:.1f}/s")
    bar.close()
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue()
    assert lines == ["collect r: 1/500 0.1/s", "collect r: 500/500 50.0/s"]
