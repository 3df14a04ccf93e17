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
peak.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import logging

log = logging.getLogger("afford.memory")

M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3  # mallopt parameters (malloc.h)
MMAP_THRESHOLD = 4 * 1024 * 1024  # blocks up to this come from the arenas, reused
TRIM_THRESHOLD = 16 * 1024 * 1024  # free memory an arena keeps before giving any back


def tune() -> bool:
    """Apply the settings (glibc only; elsewhere nothing happens). True when applied."""
    name = ctypes.util.find_library("c")
    if not name:
        return False
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
    except (OSError, AttributeError):  # not glibc (musl, macOS): its own allocator stays
        return False
    ok = mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD) == 1
    ok = mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD) == 1 and ok
    if not ok:
        log.warning("mallopt refused the allocator settings; glibc's defaults stay")
    return ok
