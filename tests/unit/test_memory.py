"""services/common/memory.py: with the allocator set, a worker thread that makes and drops
frame-sized arrays reuses the pages instead of faulting them in anew each time."""

from __future__ import annotations

import resource
import sys
import threading

import numpy as np
import psutil
import pytest

from services.common import memory

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="glibc's mallopt and RUSAGE_THREAD: Linux"
)


def frame(rng: np.random.Generator) -> float:
    """A frame's worth of array work: 640 x 480 float32 maps, made and dropped."""
    z = rng.random(480 * 640, dtype=np.float32)
    return float(np.where(z > 0.5, np.sqrt(z) * 2.0, z / 3.0).astype(np.float64).sum())


def faults_in_a_thread(rounds: int = 20) -> int:
    """Minor page faults of a thread that works ``rounds`` frames, after one to warm up."""
    out = []

    def body() -> None:
        rng = np.random.default_rng(0)
        frame(rng)  # the arena has its memory now
        before = resource.getrusage(resource.RUSAGE_THREAD).ru_minflt
        for _ in range(rounds):
            frame(rng)
        out.append(resource.getrusage(resource.RUSAGE_THREAD).ru_minflt - before)

    thread = threading.Thread(target=body)
    thread.start()
    thread.join()
    return out[0]


def test_frames_on_a_thread_reuse_their_pages():
    assert memory.tune()
    pages = 480 * 640 * 4 // 4096  # what one float32 map faults in when it is new (300)
    assert faults_in_a_thread() < pages  # 20 frames of several maps each: not thousands


def test_the_heap_is_counted_and_trimmed():
    """``heap`` counts what is allocated; ``trim`` gives freed pages between live blocks
    back (what a long run leaves behind and no threshold returns)."""
    live, _ = memory.heap()
    blocks = [bytearray(64 * 1024) for _ in range(400)]  # 25 MiB from the arena, not mmap
    grown, _ = memory.heap()
    assert grown - live > 20
    del blocks[::2]  # half freed, each between two live ones: nothing for the top to give
    _, free_before = memory.heap()
    assert free_before > 10
    resident = psutil.Process().memory_info().rss
    assert memory.trim()
    assert resident - psutil.Process().memory_info().rss > 8 * 2**20  # the freed half's pages
    assert memory.heap()[0] > grown - 15  # the live half is untouched
    del blocks
