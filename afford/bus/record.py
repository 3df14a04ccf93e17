"""``afford record`` and ``afford replay``: bus traffic to and from MCAP files (the role of
yarpdatadumper / yarpdataplayer and ``ros2 bag``; MCAP is ros2 bag's and Foxglove's format).

A recording holds one channel per concrete key, its messages as they were on the wire
(``message_encoding`` msgpack), the JSON schema of each message type from bus_schema
(schema encoding ``jsonschema``), the port's kind, owner service and congestion in the
channel's metadata, and a run manifest (``afford.manifest`` metadata: version, git commit,
robot, router, keys, start time, the AFFORD_* settings of the recording shell). Queryable
keys among those recorded (the Kinect's intrinsics, the scene, the calibration) are asked
once when recording starts and stored like a message.

Replay republishes the messages on their keys at their recorded pace (``--speed``: 2 is
twice as fast, 0 as fast as possible), serves the recorded queryables, and with
``--replace simulator,kinect`` plays only the ports of those services, so perception and
learning can run on recorded data without them.
"""

from __future__ import annotations

import dataclasses
import json
import os
import queue
import re
import signal
import socket
import subprocess
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import msgspec
import zenoh
from mcap.reader import make_reader
from mcap.writer import Writer

from bus_schema import registry
from bus_schema.header import peek_header
from services.common.bus import CONGESTION, declare_alive

REPO = Path(__file__).resolve().parents[1]
MANIFEST = "afford.manifest"


def port_of(key: str) -> registry.Port | None:
    """The registered port a concrete key belongs to (any robot, any instance), or None."""
    for port in registry.all_ports():
        if port.kind == "liveliness":
            continue
        pattern = re.escape(port.template)
        pattern = pattern.replace(re.escape("{robot}"), "[^/]+")
        pattern = pattern.replace(re.escape("[/{instance}]"), "(?:/[^/]+)?")
        if re.fullmatch(pattern, key):
            return port
    return None


def git_commit() -> str:
    """The checkout's HEAD commit ('unknown' outside a git checkout)."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True, text=True, timeout=5
        )
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"
    return out.stdout.strip() or "unknown"


def manifest(key_exprs: list[str], robot: str, router: str) -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    try:
        package = version("afford")
    except PackageNotFoundError:
        package = "unknown"
    settings = {k: v for k, v in os.environ.items() if k.startswith("AFFORD_")}
    return {
        "version": package,
        "git_commit": git_commit(),
        "robot": robot,
        "router": router,
        "keys": json.dumps(key_exprs),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "host": socket.gethostname(),
        "settings": json.dumps(settings, sort_keys=True),
    }


class Recorder:
    """Subscribes to key expressions and writes what arrives to an MCAP file from its own
    thread (Zenoh's callbacks only queue, so a slow disk never blocks the bus)."""

    def __init__(self, session: zenoh.Session, path: Path, key_exprs: list[str], info: dict):
        self.session = session
        self.path = path
        self._file = open(path, "wb")  # noqa: SIM115 (closed in close())
        self.writer = Writer(self._file)
        self.writer.start(profile="afford", library=f"afford {info.get('version', '')}")
        self.writer.add_metadata(MANIFEST, info)
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self.counts: dict[str, int] = {}
        self._queue: queue.Queue = queue.Queue()
        self._subs = [session.declare_subscriber(k, self._on_sample) for k in key_exprs]
        self._asked = [self._ask(k) for k in key_exprs]

    def _ask(self, key_expr: str) -> int:
        """Store what the queryables under ``key_expr`` serve now (nothing for streams)."""
        answered = 0
        for reply in self.session.get(key_expr, timeout=2.0):
            if reply.ok is not None:
                key = str(reply.ok.key_expr)
                port = port_of(key)
                if port is not None and port.kind == "queryable":
                    self._queue.put((key, reply.ok.payload.to_bytes(), time.time_ns()))
                    answered += 1
        return answered

    def _on_sample(self, sample: zenoh.Sample) -> None:
        self._queue.put((str(sample.key_expr), sample.payload.to_bytes(), time.time_ns()))

    def _channel(self, key: str) -> int:
        if key in self._channels:
            return self._channels[key]
        port = port_of(key)
        schema_id = 0
        metadata = {"kind": "unknown", "service": "", "congestion": "block"}
        if port is not None:
            metadata = {"kind": port.kind, "service": port.service, "congestion": port.congestion}
            if port.message is not None:
                name = port.message.__name__
                if name not in self._schemas:
                    schema = msgspec.json.encode(msgspec.json.schema(port.message))
                    self._schemas[name] = self.writer.register_schema(name, "jsonschema", schema)
                schema_id = self._schemas[name]
        channel = self.writer.register_channel(key, "msgpack", schema_id, metadata)
        self._channels[key] = channel
        return channel

    def write_pending(self, timeout: float) -> int:
        """Write what has arrived (waiting up to ``timeout`` s for the first); how many."""
        written = 0
        try:
            item = self._queue.get(timeout=timeout)
        except queue.Empty:
            return 0
        while item is not None:
            key, data, stamp = item
            header = peek_header(data)  # the publisher's own stamp, where there is a header
            published = int(header.stamp * 1e9) if header is not None else stamp
            count = self.counts.get(key, 0)
            self.writer.add_message(self._channel(key), stamp, data, published, sequence=count)
            self.counts[key] = count + 1
            written += 1
            try:
                item = self._queue.get_nowait()
            except queue.Empty:
                item = None
        return written

    def close(self) -> None:
        for sub in self._subs:
            sub.undeclare()
        self.write_pending(0.0)
        self.writer.finish()
        self._file.close()


def cmd_record(
    session: zenoh.Session,
    robot: str,
    router: str,
    key_exprs: list[str],
    output: Path,
    duration: float,
    count: int,
) -> int:
    """Record until ``duration`` s have passed, ``count`` messages were written, or
    Ctrl-C / SIGTERM; the file is always finished (its summary and index written)."""
    stop = threading.Event()
    previous = signal.signal(signal.SIGTERM, lambda *_: stop.set())
    recorder = Recorder(session, output, key_exprs, manifest(key_exprs, robot, router))
    print(f"recording {', '.join(key_exprs)} to {output} (Ctrl-C stops)", flush=True)
    started = time.monotonic()
    total = 0
    try:
        while not stop.is_set():
            if duration and time.monotonic() - started >= duration:
                break
            if count and total >= count:
                break
            total += recorder.write_pending(0.1)
    except KeyboardInterrupt:
        pass
    finally:
        recorder.close()
        signal.signal(signal.SIGTERM, previous)
    for key, n in sorted(recorder.counts.items()):
        print(f"{key:<40} {n:>7} messages")
    print(f"wrote {output}: {sum(recorder.counts.values())} messages")
    return 0


@dataclass
class Recorded:
    key: str
    kind: str
    service: str
    congestion: str
    log_time: int
    data: bytes


def _recorded(channel, message) -> Recorded:
    return Recorded(
        key=channel.topic,
        kind=channel.metadata.get("kind", "unknown"),
        service=channel.metadata.get("service", ""),
        congestion=channel.metadata.get("congestion", "block"),
        log_time=message.log_time,
        data=message.data,
    )


def recorded_manifest(path: Path) -> dict[str, str]:
    """A recording's run manifest (empty when it has none)."""
    with open(path, "rb") as handle:
        for record in make_reader(handle).iter_metadata():
            if record.name == MANIFEST:
                return dict(record.metadata)
    return {}


def stream(
    path: Path, services: set[str] | None = None, keys: list[str] | None = None
) -> Iterator[Recorded]:
    """A recording's messages in log-time order, one at a time (mcap reads it chunk by
    chunk: memory stays flat whatever the file's length); only those of ``services``, and
    on keys matching one of the key expressions ``keys``, when given."""
    exprs = [zenoh.KeyExpr(k) for k in keys or []]
    wanted: dict[str, bool] = {}
    with open(path, "rb") as handle:
        for _, channel, message in make_reader(handle).iter_messages(log_time_order=True):
            if services and channel.metadata.get("service", "") not in services:
                continue
            if exprs:
                if channel.topic not in wanted:
                    key = zenoh.KeyExpr(channel.topic)
                    wanted[channel.topic] = any(key.intersects(e) for e in exprs)
                if not wanted[channel.topic]:
                    continue
            yield _recorded(channel, message)


def read(path: Path) -> tuple[dict[str, str], list[Recorded]]:
    """A recording's manifest and all its messages in log-time order (small files: tests,
    notebooks; replay streams instead)."""
    return recorded_manifest(path), list(stream(path))


def _scan(path: Path, replace, keys):
    """The first pass: key -> its first message (the data only for queryables), the count
    of messages and the first one's log time."""
    ports: dict[str, Recorded] = {}
    total, first_log = 0, None
    for m in stream(path, replace, keys):
        total += 1
        first_log = m.log_time if first_log is None else first_log
        if m.key not in ports:
            ports[m.key] = m if m.kind == "queryable" else dataclasses.replace(m, data=b"")
    return ports, total, first_log


def _play(messages, latest, publishers, counts: dict[str, int], start_log: int, speed: float):
    """One pass: each stream message published at its time (scaled by ``speed``; 0: at
    once) from ``start_log`` on, each queryable's value served as the newest."""
    start_wall = time.monotonic()
    for m in messages:
        if m.kind == "queryable":
            latest[m.key] = m.data
            continue
        if m.log_time < start_log:
            continue
        if speed > 0:
            due = start_wall + (m.log_time - start_log) / 1e9 / speed
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        publishers[m.key].put(m.data)
        counts[m.key] = counts.get(m.key, 0) + 1


def cmd_replay(
    session: zenoh.Session,
    robot: str,
    path: Path,
    speed: float,
    replace: set[str] | None,
    keys: list[str] | None = None,
    start: float = 0.0,
    loop: bool = False,
) -> int:
    """Republish a recording (see the module's doc), streaming it: a first pass notes each
    key's kind and congestion and each queryable's first value, the second publishes.
    ``keys``: only keys matching these expressions; ``start``: from this many seconds into
    the recording; ``loop``: again from ``start`` after the end, until Ctrl-C."""
    if not path.exists():
        print(f"afford replay: no such file {path}")
        return 2
    if speed < 0 or start < 0:
        print("afford replay: --speed and --start must be >= 0 (speed 0: as fast as possible)")
        return 2
    info = recorded_manifest(path)
    ports, total, first_log = _scan(path, replace, keys)
    if not total:
        chosen = f"replace: {sorted(replace or [])}, keys: {keys or []}"
        print(f"afford replay: nothing to replay in {path} ({chosen})")
        return 1
    start_log = first_log + int(start * 1e9)
    latest = {k: m.data for k, m in ports.items() if m.kind == "queryable"}
    declared = [
        session.declare_queryable(key, _serve(latest, key), complete=True) for key in latest
    ]
    publishers = {
        key: session.declare_publisher(
            key,
            congestion_control=CONGESTION.get(m.congestion, zenoh.CongestionControl.BLOCK),
            reliability=zenoh.Reliability.RELIABLE,
        )
        for key, m in ports.items()
        if m.kind != "queryable"
    }
    token = declare_alive(session, "replay", None, robot)
    print(
        f"replaying {path} ({info.get('started', '?')}, commit {info.get('git_commit', '?')[:8]})"
        f": {total} messages on {len(ports)} keys",
        flush=True,
    )
    counts: dict[str, int] = {}
    began = time.monotonic()
    passes = 0
    try:
        while passes == 0 or loop:
            passes += 1
            _play(stream(path, replace, keys), latest, publishers, counts, start_log, speed)
            if loop and not counts:
                print(f"afford replay: nothing after {start:g} s in {path}")
                return 1
    except KeyboardInterrupt:
        pass
    finally:
        for pub in publishers.values():
            pub.undeclare()
        for queryable in declared:
            queryable.undeclare()
        token.undeclare()
    for key, n in sorted(counts.items()):
        print(f"{key:<40} {n:>7} messages")
    took = time.monotonic() - began
    print(f"replayed {sum(counts.values())} messages in {took:.1f} s ({passes} pass(es))")
    return 0


def _serve(latest: dict[str, bytes], key: str):
    def answer(query: zenoh.Query) -> None:
        try:
            query.reply(key, latest[key])
        finally:
            query.drop()

    return answer
