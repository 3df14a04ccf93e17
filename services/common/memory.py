"""glibc's allocator, set for services that make and drop megabyte arrays on threads.

A frame is 0.3-2.5 MB per array (depth, noise, point clouds). By default glibc hands an
allocation over ~128 kB to mmap (raising that bar only as such blocks are freed), and an
arena of a thread other than the main one gives its freed top back to the kernel at once
(madvise): every frame on a worker thread then faulted its pages in anew. On the Kinect's
render thread that was ~5,300 page faults and 20 ms of system time a render plus two noisy
frames, against ~150 and 0.5 ms with these settings (2026-12-18, this machine: 40 % of the
thread's CPU had been the kernel's). Blocks up to 4 MB (a frame's) come from the arenas
and an arena keeps up to 16 MB free before it gives any back; larger blocks (a learner's
kernel matrices) are still mapped and unmapped, so a service does not keep its learning's
peak. With ``AFFORD_ALLOCATOR=jemalloc`` the frame services run under jemalloc instead
(``services.allocator``: a flat resident size for more CPU), and ``heap`` and ``trim`` then
read and purge jemalloc's arenas.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import logging
import os
import re
import tracemalloc
from pathlib import Path

from bus_schema.errors import RequestError
from services import allocator

log = logging.getLogger("afford.memory")

#: The services that make and drop frames on threads, which jemalloc or else ``tune`` is for;
#: the others keep glibc's defaults (with the settings, each arena kept up to 16 MB free).
FRAME_SERVICES = allocator.FRAME_SERVICES
#: s between two ``trim`` calls of a running service (``services.common.node``)
TRIM_EVERY = 60.0

M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3  # mallopt parameters (malloc.h)
MMAP_THRESHOLD = 4 * 1024 * 1024  # blocks up to this come from the arenas, reused
TRIM_THRESHOLD = 16 * 1024 * 1024  # free memory an arena keeps before giving any back


def _libc_function(name: str):
    """glibc's function ``name``, or None (another C library, or a glibc without it)."""
    if _LIBC is None:
        return None
    return getattr(_LIBC, name, None)


def _load_libc():
    name = ctypes.util.find_library("c")  # runs ldconfig: once per process, here
    try:
        return ctypes.CDLL(name) if name else None
    except OSError:
        return None


_LIBC = _load_libc()


def _load_mallctl():
    """jemalloc's ``mallctl`` when jemalloc is this process's allocator (``services.
    allocator`` preloads it in the frame services), else None."""
    try:
        function = ctypes.CDLL(None).mallctl
    except (OSError, AttributeError):
        return None
    function.argtypes = [
        ctypes.c_char_p, ctypes.c_void_p, ctypes.POINTER(ctypes.c_size_t), ctypes.c_void_p,
        ctypes.c_size_t,
    ]  # fmt: skip
    function.restype = ctypes.c_int
    return function


_MALLCTL = _load_mallctl()
ARENAS_ALL = 4096  # MALLCTL_ARENAS_ALL: "arena.4096.purge" purges every arena


def allocator() -> str:
    """``jemalloc`` (preloaded) or ``glibc`` (or ``other``: musl, macOS)."""
    if _MALLCTL is not None:
        return "jemalloc"
    return "glibc" if _libc_function("mallopt") is not None else "other"


def _jemalloc_size(name: str) -> int:
    value, size = ctypes.c_size_t(0), ctypes.c_size_t(ctypes.sizeof(ctypes.c_size_t))
    if _MALLCTL(name.encode(), ctypes.byref(value), ctypes.byref(size), None, 0) != 0:
        return 0
    return value.value


def _jemalloc_heap() -> tuple[float, float]:
    epoch, size = ctypes.c_uint64(1), ctypes.c_size_t(ctypes.sizeof(ctypes.c_uint64))
    _MALLCTL(b"epoch", ctypes.byref(epoch), ctypes.byref(size), ctypes.byref(epoch), size)
    allocated, resident = _jemalloc_size("stats.allocated"), _jemalloc_size("stats.resident")
    return allocated / 2**20, max(resident - allocated, 0) / 2**20


def tune() -> bool:
    """Apply the settings (glibc only; under jemalloc, whose own decay gives unused pages
    back, and elsewhere nothing happens). True when applied."""
    if _MALLCTL is not None:
        return False
    mallopt = _libc_function("mallopt")
    if mallopt is None:  # not glibc (musl, macOS): its own allocator stays
        return False
    ok = mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD) == 1
    ok = mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD) == 1 and ok
    if not ok:
        log.warning("mallopt refused the allocator settings; glibc's defaults stay")
    return ok


def trim() -> bool:
    """Give the free pages inside every arena back to the kernel (glibc's ``malloc_trim``):
    what a long run's freed blocks left in the middle of the heap, which no threshold
    returns, so the resident size follows the live heap. True when glibc did it (under
    jemalloc: every arena's unused pages purged, True when jemalloc did it)."""
    if _MALLCTL is not None:
        return _MALLCTL(f"arena.{ARENAS_ALL}.purge".encode(), None, None, None, 0) == 0
    malloc_trim = _libc_function("malloc_trim")
    return bool(malloc_trim(0)) if malloc_trim is not None else False


class _Mallinfo2(ctypes.Structure):
    """glibc's ``struct mallinfo2`` (malloc.h, glibc >= 2.33): every field a size_t."""

    _fields_ = [
        (name, ctypes.c_size_t)
        for name in (
            "arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks",
            "fsmblks", "uordblks", "fordblks", "keepcost",
        )
    ]  # fmt: skip


def _mallinfo2():
    function = _libc_function("mallinfo2")  # None: not glibc, or one older than 2.33
    if function is not None:
        function.restype = _Mallinfo2
    return function


_MALLINFO2 = _mallinfo2()


def heap() -> tuple[float, float]:
    """(MiB the C heap has handed out and not had back, MiB it holds free), glibc's
    own count over every arena and mapped block: live native objects (Zenoh's, SQLite's,
    numpy's, Python's) against the allocator's spare. A resident size that grows while
    the first stays flat is the allocator keeping pages, not a leak. Under jemalloc, its
    own count (allocated, and resident but not allocated). (-1, -1) without either."""
    if _MALLCTL is not None:
        return _jemalloc_heap()
    if _MALLINFO2 is None:
        return -1.0, -1.0
    info = _MALLINFO2()
    return (info.uordblks + info.hblkhd) / 2**20, info.fordblks / 2**20


#: Services whose Python allocations are traced (tracemalloc), comma-separated or ``all``;
#: read at start. Tracing slows every allocation (about twice): a diagnosis, not a default.
TRACE_ENV = "AFFORD_TRACE_MEMORY"
TRACE_FRAMES = 12  # frames kept per allocation: enough to reach the service's own code
_trace_dir: Path | None = None


def start_tracing(service: str, data_dir: str | Path) -> bool:
    """Trace this process's Python allocations if ``AFFORD_TRACE_MEMORY`` names
    ``service``; snapshots then go to ``<data_dir>/trace/``. True when tracing."""
    global _trace_dir
    wanted = {s.strip() for s in os.environ.get(TRACE_ENV, "").split(",") if s.strip()}
    if service not in wanted and "all" not in wanted:
        return False
    tracemalloc.start(TRACE_FRAMES)
    _trace_dir = Path(data_dir) / "trace"
    log.info("tracing Python allocations; snapshots in %s", _trace_dir)
    return True


def traced() -> float:
    """MiB of Python allocations alive now, when tracing; -1 when not."""
    return tracemalloc.get_traced_memory()[0] / 2**20 if tracemalloc.is_tracing() else -1.0


def dump(service: str, instance: str, label: str) -> str:
    """Write a tracemalloc snapshot ``<service>-<instance>-<label>.tracemalloc`` to the
    trace folder and return its path ("" when not tracing). ``label`` must be a short
    name (letters, digits, ``-``, ``_``): it becomes part of a file name."""
    if not label or _trace_dir is None or not tracemalloc.is_tracing():
        return ""
    if not re.fullmatch(r"[A-Za-z0-9_-]{1,40}", label):
        raise RequestError(
            f"a trace label is 1-40 letters, digits, '-' or '_', not {label!r}", field="trace"
        )
    _trace_dir.mkdir(parents=True, exist_ok=True)
    path = _trace_dir / f"{service}-{instance}-{label}.tracemalloc"
    tmp = path.with_suffix(".part")
    tracemalloc.take_snapshot().dump(str(tmp))
    tmp.replace(path)  # whole or absent: the reader never sees half a snapshot
    return str(path)
