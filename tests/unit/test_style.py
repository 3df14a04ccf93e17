"""The codebase stays `ruff check` and `ruff format` clean (config in pyproject.toml)."""

from __future__ import annotations

import subprocess
import sys

from tests.procs import REPO


def test_ruff_check_and_format_are_clean():
    for args in (["check", "."], ["format", "--check", "."]):
        out = subprocess.run(
            [sys.executable, "-m", "ruff", *args], cwd=REPO, capture_output=True, text=True
        )
        assert out.returncode == 0, out.stdout + out.stderr
