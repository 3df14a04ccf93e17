"""Independent seeded jobs on every core: threads for LibSVM's work, processes for Python's.

Each job carries its own seed, so the results are those of running the jobs in turn, in
order; only the wall time changes. ``run(calls)`` uses threads: LibSVM (every SVM here)
lets go of Python's lock while it fits and predicts, so threads keep both cores busy
without a process per core (a worker process importing scikit-learn held ~0.3 GiB) and
without starting one (2-3 s a pool). ``run(calls, processes=True)`` is for jobs that are
Python loops (the SOM's), which threads would take in turn: joblib's loky workers, fresh
processes started by exec, not forks, so a service's Zenoh session is never copied into
them; they end ``IDLE`` s after their last job. ``JOBS``: one per core, at most 4.
"""

from __future__ import annotations

import os

JOBS = max(1, min(4, os.cpu_count() or 1))
IDLE = 10  # s a process pool's workers wait for more jobs before they end

__all__ = ["JOBS", "delayed", "run"]


def delayed(function):
    """``delayed(f)(*args, **kwargs)``: the call as a (function, args, kwargs) job, as
    joblib's ``delayed`` makes it (joblib itself is loaded only to run jobs)."""

    def job(*args, **kwargs):
        return function, args, kwargs

    return job


def run(calls: list, processes: bool = False) -> list:
    """The results of ``delayed`` calls, in order; in this thread when one job or one core."""
    if JOBS == 1 or len(calls) <= 1:
        return [f(*a, **k) for f, a, k in calls]
    from joblib import Parallel

    n = min(JOBS, len(calls))
    if processes:
        return Parallel(n_jobs=n, backend="loky", idle_worker_timeout=IDLE)(calls)
    return Parallel(n_jobs=n, backend="threading")(calls)
