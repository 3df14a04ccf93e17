"""Independent seeded jobs on every core: threads for LibSVM's work, processes for Python's.

Each job carries its own seed, so the results are those of running the jobs in turn, in
order; only the wall time changes. ``run(calls)`` uses threads: LibSVM (every SVM here)
lets go of Python's lock while it fits and predicts, so threads keep both cores busy
without a process per core (a worker process importing scikit-learn held ~0.3 GiB) and
without starting one (2-3 s a pool). ``run(calls, processes=True)`` is for jobs that are
Python loops (the SOM's), which threads would take in turn: joblib's loky workers, fresh
processes started by exec, not forks, so a service's Zenoh session is never copied into
them; they end ``IDLE`` s after their last job. ``JOBS``: one per core, at most 4. A worker
process that dies before its result (killed, out of memory) fails the whole ``run`` with
``WorkerLost``, never a hang; the next ``run`` starts a fresh pool. A worker whose parent
dies (a service killed mid-learn) ends within ``ORPHAN_CHECK`` s: nothing would take its
result, and an orphan would keep its memory until its idle timeout, which it never reaches
(it waits on a parent that is gone).
"""

from __future__ import annotations

import os
import threading
import time
from concurrent.futures.process import BrokenProcessPool

JOBS = max(1, min(4, os.cpu_count() or 1))


def _processes() -> int:
    """``AFFORD_LEARN_PROCESSES``: at most this many processes run a ``processes=True`` run's
    jobs at once (default ``JOBS``). Each worker holds its own imports and its jobs' data
    (docs/results.md, "Cost of a run"); 1 runs them in the calling process, with no worker
    at all: the bound for a host short of memory, at the cost of the Python-bound stages
    running one job at a time (the results are the same)."""
    value = os.environ.get("AFFORD_LEARN_PROCESSES", "")
    if not value:
        return JOBS
    if not value.isdigit() or int(value) < 1:
        raise ValueError(f"AFFORD_LEARN_PROCESSES must be a whole number >= 1, not {value!r}")
    return int(value)


PROCESSES = _processes()
IDLE = 10  # s a process pool's workers wait for more jobs before they end
ORPHAN_CHECK = 0.5  # s between a worker's looks at whether its parent still lives
_watching = threading.Lock()
_watcher: threading.Thread | None = None

__all__ = ["JOBS", "WorkerLost", "delayed", "run"]


class WorkerLost(RuntimeError):
    """A worker process ended before it gave its job's result; no result of the run is kept."""


def delayed(function):
    """``delayed(f)(*args, **kwargs)``: the call as a (function, args, kwargs) job, as
    joblib's ``delayed`` makes it (joblib itself is loaded only to run jobs)."""

    def job(*args, **kwargs):
        return function, args, kwargs

    return job


def _end_when_orphaned(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(ORPHAN_CHECK)
    os._exit(1)  # no one is left to take a result: end now, without cleaning up


def _watch(parent: int) -> None:
    """Start the orphan watch in this worker process (once)."""
    global _watcher
    with _watching:
        if _watcher is None and os.getpid() != parent:
            _watcher = threading.Thread(target=_end_when_orphaned, args=(parent,), daemon=True)
            _watcher.start()


def _in_worker(parent: int, function, args, kwargs):
    """One job in a worker process (the watch started, should the initializer not have)."""
    _watch(parent)
    return function(*args, **kwargs)


def run(calls: list, processes: bool = False) -> list:
    """The results of ``delayed`` calls, in order; in this thread when one job or one core."""
    if JOBS == 1 or len(calls) <= 1:
        return [f(*a, **k) for f, a, k in calls]
    from joblib import Parallel

    n = min(JOBS, len(calls))
    if processes:
        n = min(n, PROCESSES)
        if n == 1:  # one process at a time: this one, without a pool beside it
            return [f(*a, **k) for f, a, k in calls]
        try:
            parent = os.getpid()
            jobs = [(_in_worker, (parent, f, a, k), {}) for f, a, k in calls]
            return Parallel(
                n_jobs=n,
                backend="loky",
                idle_worker_timeout=IDLE,
                initializer=_watch,  # at the worker's start: one never given a job ends too
                initargs=(parent,),
            )(jobs)
        except BrokenProcessPool as exc:  # joblib's TerminatedWorkerError is one
            raise WorkerLost(
                f"a worker process died before its job's result ({type(exc).__name__}: "
                f"{str(exc).splitlines()[0] if str(exc) else 'no reason given'}); "
                "nothing of this run was kept"
            ) from None
    return Parallel(n_jobs=n, backend="threading")(calls)
