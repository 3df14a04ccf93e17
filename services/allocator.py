"""The frame services' C allocator, on request jemalloc, preloaded by re-executing the service.

The Kinect and perception make and drop megabyte arrays on several threads (the stream's
worker, the RPC workers, Zenoh's own threads receiving frames). Under glibc's malloc each
of those threads gets its own arena, and an arena keeps the pages its freed frames leave
between live blocks: a perception's resident size grows by a few MiB over a thesis-size
run, all of it the arenas' free space (its live C heap flat; docs/testing.md). jemalloc
gives pages that stay unused back to the kernel on a timer of its own (``dirty_decay_ms``),
from every arena, so the resident size follows the working set: flat over the same run,
but perception's CPU per interaction was about 1.5 times glibc's (its pipeline's cloud
stage four times as slow; why, not found: docs/testing.md), so glibc's malloc, tuned
(``services.common.memory``), stays the default and ``AFFORD_ALLOCATOR=jemalloc`` is for
a long-running robot that would rather spend the CPU than the memory.

An allocator is chosen when a process starts, so with ``AFFORD_ALLOCATOR=jemalloc``,
``python -m services.kinect`` (or ``.perception``) re-executes itself once with
``LD_PRELOAD`` naming the library, from this package's first import and before anything
else is loaded: the launcher, compose and the tests need only the variable. Where no
libjemalloc is installed the service keeps glibc's and says so in its log. Standard
library only: this runs before the service's imports.
"""

from __future__ import annotations

import glob
import os
import signal
import sys

#: ``glibc`` (the default) or ``jemalloc``
ALLOCATOR_ENV = "AFFORD_ALLOCATOR"
#: The services the re-execution is for (services.common.memory.FRAME_SERVICES)
FRAME_SERVICES = frozenset({"kinect", "perception"})
#: Unused pages go back to the kernel after 1 s (jemalloc's 10 s, or 30 s, cost perception
#: the same CPU here: benchmarks/bench_collect.py); a background thread purges, so no frame
#: waits on it (without one, perception's CPU per interaction rose by another fifth).
JEMALLOC_CONF = "background_thread:true,dirty_decay_ms:1000,muzzy_decay_ms:0"
#: Where Debian, Ubuntu and Fedora put the library (``apt-get install libjemalloc2``)
CANDIDATES = (
    "/usr/lib/*-linux-gnu/libjemalloc.so.2",
    "/usr/lib64/libjemalloc.so.2",
    "/usr/lib/libjemalloc.so.2",
    "/usr/local/lib/libjemalloc.so.2",
)


def jemalloc_library() -> str | None:
    """The installed libjemalloc's path, or None."""
    for pattern in CANDIDATES:
        found = sorted(glob.glob(pattern))
        if found:
            return found[0]
    return None


def preload_environment(service: str, environ: dict[str, str]) -> dict[str, str] | None:
    """The environment to re-execute ``service`` in, with jemalloc preloaded; None when the
    process should go on as it is: not a frame service, jemalloc not asked for, no library
    installed, or the library already preloaded (this is the re-executed one)."""
    if service not in FRAME_SERVICES or environ.get(ALLOCATOR_ENV, "glibc") != "jemalloc":
        return None
    library = jemalloc_library()
    preloaded = environ.get("LD_PRELOAD", "")
    if library is None or library in preloaded.replace(":", " ").split():
        return None
    env = dict(environ)
    env["LD_PRELOAD"] = f"{library} {preloaded}".strip()
    env.setdefault("MALLOC_CONF", JEMALLOC_CONF)
    return env


def service_of(argv: list[str]) -> str:
    """``kinect`` for ``python -m services.kinect``: the module after ``-m``'s last part
    but one ('' when there is none)."""
    k = argv.index("-m")
    parts = argv[k + 1].split(".")
    return parts[1] if len(parts) > 1 else ""


def reexec_with_jemalloc(argv: list[str]) -> None:
    """Replace this process by itself with jemalloc preloaded, when ``preload_environment``
    says so (otherwise return). The pid stays, and so does the signal mask: a SIGTERM held
    by the spawner waits across the exec as it does across the first one."""
    env = preload_environment(service_of(argv), dict(os.environ))
    if env is not None:
        # held from here to the new image's handler (services/__init__.py unblocks them):
        # a stop sent during the exec waits for it instead of killing the process
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM, signal.SIGINT})
        os.execve(sys.executable, argv, env)
