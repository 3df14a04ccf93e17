"""Starting a service process so that no stop request is lost (``services/__init__.py``)."""

from __future__ import annotations

import signal


def hold_stop_signals() -> None:
    """A ``preexec_fn`` for a ``python -m services.<name>`` child: SIGTERM and SIGINT
    blocked across the exec, so one sent before the service installs its handler waits in
    the kernel and is handled then (the service unblocks them once it can). Only for
    service processes (``services.is_service_command``): another program would never
    unblock them."""
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM, signal.SIGINT})
