"""One process per service; each folder holds one, started with ``python -m services.<name>``.

A service's stop request is taken from its first line of Python: while ``python -m
services.<name>`` imports this package (before its own, slow imports: seconds on a busy
machine), SIGTERM and SIGINT are given a handler that sets ``STOP``, which ``run_service``
then serves, so a stop during start-up is a clean exit too. A spawner that starts a service
with both signals blocked (``services.common.starting.hold_stop_signals``, as the launcher
and the tests do) closes the last gap, the interpreter's own start: a signal sent then waits
in the kernel until this handler is there. With ``AFFORD_ALLOCATOR=jemalloc`` the Kinect and
perception first re-execute themselves with jemalloc preloaded (``services.allocator``),
the stop signals held across that exec too."""

import signal as _signal
import sys as _sys
import threading as _threading

#: set by SIGTERM or SIGINT from the moment ``python -m services.<name>`` imports this package
STOP = _threading.Event()


def is_service_command(argv: list[str]) -> bool:
    """Whether a command line runs a service: ``python [options] -m services.<name>`` (not
    ``python -m afford.cli``, which imports this package too). Read here on the
    interpreter's own command line, and by the spawners on the one they start."""
    if "-m" not in argv:
        return False
    k = argv.index("-m")
    return k + 1 < len(argv) and argv[k + 1].startswith("services.")


if is_service_command(getattr(_sys, "orig_argv", [])):
    from services.allocator import reexec_with_jemalloc as _reexec

    _reexec(_sys.orig_argv)  # the Kinect and perception: once, before anything is loaded
    for _sig in (_signal.SIGTERM, _signal.SIGINT):
        _signal.signal(_sig, lambda *_: STOP.set())
    _signal.pthread_sigmask(_signal.SIG_UNBLOCK, {_signal.SIGTERM, _signal.SIGINT})
