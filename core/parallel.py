"""Independent seeded jobs on every core (joblib's loky worker processes).

Each job carries its own seed, so the results are those of running the jobs in turn, in
order; only the wall time changes. Workers are fresh processes started by exec, not forks,
so a service's Zenoh session is never copied into them. ``JOBS``: one per core, at most 4.
"""

from __future__ import annotations

import os

JOBS = max(1, min(4, os.cpu_count() or 1))

__all__ = ["JOBS", "delayed", "run"]


def delayed(function):
    """``delayed(f)(*args, **kwargs)``: the call as a (function, args, kwargs) job, as
    joblib's ``delayed`` makes it (joblib itself is loaded only to run jobs)."""

    def job(*args, **kwargs):
        return function, args, kwargs

    return job


def run(calls: list) -> list:
    """The results of ``delayed`` calls, in order; in this process when one job or one core."""
    if JOBS == 1 or len(calls) <= 1:
        return [f(*a, **k) for f, a, k in calls]
    from joblib import Parallel

    return Parallel(n_jobs=min(JOBS, len(calls)), backend="loky")(calls)
