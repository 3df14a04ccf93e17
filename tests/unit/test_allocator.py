"""services/allocator.py: which frame services re-execute under jemalloc, and
services/common/memory.py's count and purge of jemalloc's heap in a process that has it."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from services import allocator

LIBRARY = allocator.jemalloc_library()
needs_jemalloc = pytest.mark.skipif(
    LIBRARY is None, reason="libjemalloc2 is not installed (scripts/setup.sh installs it)"
)


ASK = {allocator.ALLOCATOR_ENV: "jemalloc"}


@needs_jemalloc
def test_a_frame_service_asked_for_jemalloc_gets_it_preloaded_once():
    env = allocator.preload_environment("perception", {**ASK, "LD_PRELOAD": "/opt/x.so", "A": "1"})
    assert env["LD_PRELOAD"].split() == [LIBRARY, "/opt/x.so"]  # the spawner's kept
    assert env["MALLOC_CONF"] == allocator.JEMALLOC_CONF and env["A"] == "1"
    assert allocator.preload_environment("kinect", env) is None  # the re-executed one goes on
    mine = allocator.preload_environment("kinect", {**ASK, "MALLOC_CONF": "narenas:1"})
    assert mine["MALLOC_CONF"] == "narenas:1"  # a user's own settings win


def test_by_default_and_in_other_services_glibc_stays():
    assert allocator.preload_environment("perception", {}) is None
    assert allocator.preload_environment("kinect", {allocator.ALLOCATOR_ENV: "glibc"}) is None
    assert allocator.preload_environment("simulator", ASK) is None
    assert allocator.preload_environment("router", ASK) is None


def test_the_service_is_read_from_the_command_line():
    assert allocator.service_of(["python", "-X", "dev", "-m", "services.kinect"]) == "kinect"
    assert allocator.service_of(["python", "-m", "services"]) == ""


PROBE = """
import json
from services.common import memory
live, _ = memory.heap()
blocks = [bytearray(64 * 1024) for _ in range(400)]  # 25 MiB
grown, _ = memory.heap()
del blocks
print(json.dumps({"allocator": memory.allocator(), "live": live, "grown": grown,
                  "tuned": memory.tune(), "purged": memory.trim()}))
"""


@needs_jemalloc
def test_the_heap_is_jemallocs_count_where_it_is_preloaded():
    env = allocator.preload_environment("perception", {**ASK, "PATH": "/usr/bin"})
    out = subprocess.run(
        [sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, check=True
    )
    seen = json.loads(out.stdout)
    assert seen["allocator"] == "jemalloc"
    assert seen["grown"] - seen["live"] > 20  # what was allocated, counted by jemalloc
    assert seen["tuned"] is False  # glibc's settings are not for it
    assert seen["purged"] is True  # every arena's unused pages purged
