"""What made the page: the commit, the packages, the run's settings, the machine."""

from __future__ import annotations

import os
import platform
import sys
import time

PACKAGES = ("afford", "eclipse-zenoh", "pybullet", "mujoco", "scikit-learn", "numpy", "scipy")


def provenance(report, run: str, config: dict) -> None:
    """What made this page: the commit, the packages, the run's settings, the machine."""
    from importlib.metadata import PackageNotFoundError, version

    def installed(name: str) -> str:
        try:
            return version(name)
        except PackageNotFoundError:
            return "not installed"

    from afford.bus.record import git_commit

    commit = git_commit()
    rows = [
        ["written", time.strftime("%Y-%m-%d %H:%M:%S %Z")],
        ["commit", commit],
        ["python", sys.version.split()[0]],
        ["machine", f"{platform.node()} ({platform.machine()}, {os.cpu_count()} CPUs)"],
        ["run", run],
        *[[f"run setting {k}", str(v)] for k, v in sorted(config.items())],
        *[[f"package {p}", installed(p)] for p in PACKAGES],
        *[[k, v] for k, v in sorted(os.environ.items()) if k.startswith("AFFORD_")],
    ]
    report.section("Provenance", report.table(["what", "value"], rows))
