"""What a crash leaves behind: worker processes that die or lose their parent
(``core.parallel``), and model files written whole or not at all
(``services.common.models``)."""

from __future__ import annotations

import contextlib
import logging
import os
import pickle
import subprocess
import sys
import textwrap
import time

import psutil
import pytest

from core import parallel
from services.common.models import load_newest, save, save_json
from tests.procs import REPO

log = logging.getLogger("test")


def _exit_now(code: int) -> None:
    os._exit(code)  # a worker dying mid-job, as under kill -9 or the OOM killer


def test_a_worker_that_dies_fails_the_run_clearly_and_the_next_run_works(monkeypatch):
    monkeypatch.setattr(parallel, "JOBS", 2)  # processes even on a one-core machine
    jobs = [parallel.delayed(_exit_now)(3), parallel.delayed(abs)(-1)]
    with pytest.raises(parallel.WorkerLost, match="worker process died"):
        parallel.run(jobs, processes=True)
    assert parallel.run([parallel.delayed(abs)(-i) for i in range(4)], processes=True) == [
        0,
        1,
        2,
        3,
    ]


def test_workers_end_when_their_parent_is_killed(tmp_path):
    script = textwrap.dedent(
        """
        import sys, time
        from core import parallel
        parallel.JOBS = 2
        def spin(_):
            started = time.time()
            while time.time() - started < 120:
                pass
        print("running", flush=True)
        parallel.run([parallel.delayed(spin)(i) for i in range(2)], processes=True)
        """
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script],
        cwd=REPO,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout.readline().strip() == "running"
        parent = psutil.Process(proc.pid)
        children: list[psutil.Process] = []
        workers: list[psutil.Process] = []
        deadline = time.monotonic() + 60
        while len(workers) < 2:  # both workers started and spinning
            assert time.monotonic() < deadline, "the workers did not start within 60 s"
            workers = [c for c in parent.children() if "popen_loky" in " ".join(c.cmdline())]
            workers = [w for w in workers if sum(w.cpu_times()[:2]) > 0.2]
            time.sleep(0.05)
        children = parent.children(recursive=True)
        proc.kill()
        proc.wait(10)
        _, alive = psutil.wait_procs(children, timeout=10)
        assert not alive, f"still running after their parent was killed: {alive}"
    finally:
        proc.kill()
        for child in children:  # only the killed script's, should the check above fail
            with contextlib.suppress(psutil.Error):
                child.kill()


def test_models_are_written_whole_and_leftovers_of_dead_writers_removed(tmp_path):
    save(tmp_path / "m-1.pkl", {"weights": [1, 2]})
    save_json(tmp_path / "m-1.json", {"file": "m-1.pkl"})
    assert pickle.loads((tmp_path / "m-1.pkl").read_bytes()) == {"weights": [1, 2]}
    # a writer killed mid-write leaves its temporary file, never a file under the name
    dead = psutil.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    left = tmp_path / f"m-2.pkl.{dead.pid}.tmp"
    left.write_bytes(b"\x80\x05half a pick")
    live = tmp_path / f"m-3.pkl.{os.getppid()}.tmp"  # another live process writing now
    live.write_bytes(b"being written")
    model, record, problem = load_newest(tmp_path, "m-*.json", dict, log)
    assert (model, record["file"], problem) == ({"weights": [1, 2]}, "m-1.pkl", "")
    assert not left.exists() and live.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m-1.json", "m-1.pkl", live.name]


def test_one_process_runs_the_jobs_here_with_the_same_results(monkeypatch):
    jobs = [parallel.delayed(divmod)(i * 7, 3) for i in range(5)]
    monkeypatch.setattr(parallel, "JOBS", 2)
    pooled = parallel.run(jobs, processes=True)
    monkeypatch.setattr(parallel, "PROCESSES", 1)
    here = parallel.run([parallel.delayed(os.getpid)() for _ in range(3)], processes=True)
    assert here == [os.getpid()] * 3  # no worker process started
    assert parallel.run(jobs, processes=True) == pooled


def test_a_bad_process_bound_is_refused_by_name(monkeypatch):
    monkeypatch.setenv("AFFORD_LEARN_PROCESSES", "two")
    with pytest.raises(ValueError, match="AFFORD_LEARN_PROCESSES must be a whole number"):
        parallel._processes()
    monkeypatch.setenv("AFFORD_LEARN_PROCESSES", "3")
    assert parallel._processes() == 3


def test_a_stop_that_outlives_its_bound_dumps_every_threads_stack():
    """A process whose stop is held past its bound (here its main thread stuck in a long
    call, as a C call holding the interpreter would hold it) says so before it is killed:
    every thread's stack on stderr, written by faulthandler's own thread, naming the call."""
    import subprocess
    import sys

    from tests.procs import REPO

    code = (
        "import logging, threading, time\n"
        "from services.common.config import ServiceConfig\n"
        "from services.common.node import watch_the_stop\n"
        "threading.Thread(target=lambda: time.sleep(30), name='an op', daemon=True).start()\n"
        "bound = watch_the_stop(ServiceConfig(close_timeout=0.25), logging.getLogger('t'))\n"
        "print(f'bound {bound}', flush=True)\n"
        "def stuck_in_a_long_call():\n"
        "    time.sleep(3)\n"
        "stuck_in_a_long_call()\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0 and "bound 1.0" in done.stdout, done.stderr
    assert "Timeout (0:00:01)!" in done.stderr, done.stderr
    assert "stuck_in_a_long_call" in done.stderr and "Thread" in done.stderr, done.stderr


def test_only_a_service_process_takes_its_stop_signals_from_its_first_line():
    """``python -m services.<name>`` (with or without interpreter options) is a service; the
    CLI (``python -m afford.cli``, which imports ``services`` too), pytest and a worker
    process are not: their SIGINT stays theirs."""
    import services

    started = services.is_service_command
    assert started(["python", "-m", "services.kinect"])
    assert started(["/usr/bin/python3", "-X", "dev", "-m", "services.router"])
    assert not started(["python", "-m", "afford.cli", "write", "demo/rate", "{}"])
    assert not started(["python", "-m", "pytest", "tests"])
    assert not started(["python", "-c", "from multiprocessing.spawn import spawn_main"])
    assert not started(["python", "-m"])
    done = subprocess.run(  # the CLI's SIGINT is still a KeyboardInterrupt
        [sys.executable, "-c", "import services, signal; print(signal.getsignal(signal.SIGINT))"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert "default_int_handler" in done.stdout, done.stdout + done.stderr
