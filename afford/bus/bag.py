"""``afford bag info FILE.mcap``: what a recording holds (``ros2 bag info``): its duration,
start, size, each key with its message count, mean rate, message type and kind, and the run
manifest it was recorded with. Read from the file's summary section; a recording cut short
(no summary: the recorder was killed) is read message by message instead."""

from __future__ import annotations

import json
import struct
import sys
import time
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader, make_reader

from afford.bus.record import MANIFEST, recorded_manifest

MAGIC = b"\x89MCAP0\r\n"


def bag_info(path: Path) -> dict:
    """The figures ``afford bag info`` prints, as a dict."""
    channels: dict[int, dict] = {}
    summary = None
    with open(path, "rb") as handle:
        if handle.read(len(MAGIC)) != MAGIC:
            raise ValueError("no MCAP magic at its start")
        handle.seek(0)
        try:
            summary = make_reader(handle).get_summary()
        except (McapError, ValueError, struct.error):  # no footer: the file was cut short
            summary = None
    manifest: dict[str, str] = {}
    if summary is not None and summary.statistics is not None:
        stats = summary.statistics
        counts = dict(stats.channel_message_counts)
        start, end = stats.message_start_time, stats.message_end_time
        for cid, channel in summary.channels.items():
            channels[cid] = _channel(channel, summary.schemas.get(channel.schema_id))
        manifest = recorded_manifest(path)
    else:  # read from the start, record by record, as far as the file goes
        counts, start, end = {}, None, None
        with open(path, "rb") as handle:
            reader = NonSeekingReader(handle, record_size_limit=1 << 30)
            try:
                for schema, channel, message in reader.iter_messages(log_time_order=False):
                    if channel.id not in channels:
                        channels[channel.id] = _channel(channel, schema)
                    counts[channel.id] = counts.get(channel.id, 0) + 1
                    start = message.log_time if start is None else min(start, message.log_time)
                    end = message.log_time if end is None else max(end, message.log_time)
            except (McapError, ValueError, struct.error, EOFError):
                pass  # where the recording was cut
        with open(path, "rb") as handle:
            try:
                for record in NonSeekingReader(handle).iter_metadata():
                    if record.name == MANIFEST:
                        manifest = dict(record.metadata)
            except (McapError, ValueError, struct.error, EOFError):
                pass  # a cut recording: the manifest as far as it was written
    duration = (end - start) / 1e9 if start is not None and end is not None else 0.0
    keys = []
    for cid, info in sorted(channels.items(), key=lambda kv: kv[1]["key"]):
        n = counts.get(cid, 0)
        keys.append({**info, "count": n, "rate": n / duration if duration > 0 else 0.0})
    return {
        "file": str(path),
        "bytes": path.stat().st_size,
        "summary": summary is not None,
        "start": start / 1e9 if start is not None else None,
        "duration": duration,
        "messages": sum(counts.values()),
        "keys": keys,
        "manifest": manifest,
    }


def _channel(channel, schema) -> dict:
    return {
        "key": channel.topic,
        "type": schema.name if schema is not None else "",
        "kind": channel.metadata.get("kind", ""),
        "service": channel.metadata.get("service", ""),
    }


def cmd_bag_info(path: Path, as_json: bool) -> int:
    if not path.exists():
        print(f"afford bag info: no such file {path}", file=sys.stderr)
        return 2
    try:
        info = bag_info(path)
    except (McapError, ValueError, OSError) as exc:
        print(f"afford bag info: {path} is not a readable MCAP file: {exc}", file=sys.stderr)
        return 2
    if as_json:
        print(json.dumps(info))
        return 0
    started = (
        time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(info["start"])) if info["start"] else "-"
    )
    print(f"file:      {info['file']} ({info['bytes'] / 1e6:.1f} MB)")
    print(f"start:     {started}")
    print(f"duration:  {info['duration']:.2f} s")
    print(
        f"messages:  {info['messages']}" + ("" if info["summary"] else " (no summary: cut short)")
    )
    print(f"{'key':<40} {'count':>8} {'Hz':>8}  {'kind':<10} type")
    for k in info["keys"]:
        print(f"{k['key']:<40} {k['count']:>8} {k['rate']:>8.2f}  {k['kind']:<10} {k['type']}")
    if info["manifest"]:
        print("manifest:")
        for name, value in sorted(info["manifest"].items()):
            print(f"  {name}: {value}")
    return 0
