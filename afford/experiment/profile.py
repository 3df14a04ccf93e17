"""Where a collection's time goes: ``afford collect --profile FILE``.

Every service counts the wall time of its named stages (``services.common.stats``: each
answered op as ``rpc:<op>``, and the inner steps: the simulator's ``physics`` and
``state``, the Kinect's ``render``, ``noise``, ``encode``, ``sync``, ``rebuild``,
perception's ``grab`` and ``detect``); the collector times every call it makes. The profile
is the difference of two polls of every live instance's ``stats``, one just before the
first interaction and one after the last, divided by the interactions stored in between,
beside the client's own timings of the same calls: the gap between a client's time for an
op and the server's ``rpc:<op>`` is the bus (encoding, routing, queueing).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import msgspec

from bus_schema.rpc import StatsReply


def service_delta(before: dict[str, tuple], after: dict[str, tuple]) -> dict[str, dict]:
    """Per instance label: CPU seconds, RSS before/after (MiB), each stage's count and
    seconds between the two polls (``afford.bus.introspect.poll`` results). An instance that
    restarted in between counts from zero."""
    out = {}
    for label, (now, _) in sorted(after.items()):
        then: StatsReply | None = before.get(label, (None, 0.0))[0]
        if then is not None and then.pid != now.pid:
            then = None
        stages = {}
        for name, t in now.stages.items():
            old = then.stages.get(name) if then is not None else None
            count = t.count - (old.count if old else 0)
            if count:
                stages[name] = {"count": count, "seconds": t.seconds - (old.seconds if old else 0)}
        out[label] = {
            "cpu_seconds": now.cpu_seconds - (then.cpu_seconds if then else 0.0),
            "rss_before": then.rss_mb if then else float("nan"),
            "rss_after": now.rss_mb,
            "stages": stages,
        }
    return out


def client_totals(latency: dict[str, dict]) -> dict[str, dict]:
    """The collector's own timing of each op (``CollectionProgress.latency``) in the
    profile's terms: calls, total seconds, p50/p99/max ms."""
    return {
        op: {
            "count": t["n"],
            "seconds": t["seconds"],
            "p50_ms": t["p50"],
            "p99_ms": t["p99"],
            "max_ms": t["max"],
        }
        for op, t in latency.items()
    }


def build(wall: float, interactions: int, workers: int, client: dict, services: dict) -> dict:
    return {
        "wall_seconds": wall,
        "interactions": interactions,
        "workers": workers,
        "client": client,
        "services": services,
    }


def write(profile: dict, path: Path) -> None:
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(msgspec.to_builtins(profile), indent=1))
    tmp.replace(path)


def lines(profile: dict) -> list[str]:
    """The profile as text: per interaction, the client's time in each op; each service's
    CPU and its stages (ms and calls per interaction, ms per call)."""
    n = max(profile["interactions"], 1)
    wall = profile["wall_seconds"]
    out = [
        f"{profile['interactions']} interactions in {wall:.1f} s on {profile['workers']} "
        f"worker(s): {n / wall if wall else 0:.2f}/s, {1e3 * wall / n:.0f} ms wall each",
        "client (the collector), per interaction: op  calls  ms  (p50 / p99 ms per call)",
    ]
    for op, t in profile["client"].items():
        out.append(
            f"  {op:<24} {t['count'] / n:>5.2f} {1e3 * t['seconds'] / n:>8.1f}"
            f"   ({t['p50_ms']:.1f} / {t['p99_ms']:.1f})"
        )
    out.append("services, per interaction: CPU ms; stage  calls  ms  (ms per call)")
    total_cpu = 0.0
    for label, s in profile["services"].items():
        total_cpu += s["cpu_seconds"]
        out.append(
            f"  {label:<24} cpu {1e3 * s['cpu_seconds'] / n:>7.1f} ms"
            f"   rss {s['rss_before']:.0f} -> {s['rss_after']:.0f} MiB"
        )
        ranked = sorted(s["stages"].items(), key=lambda kv: -kv[1]["seconds"])
        for name, t in ranked:
            out.append(
                f"    {name:<22} {t['count'] / n:>7.2f} {1e3 * t['seconds'] / n:>8.1f}"
                f"   ({1e3 * t['seconds'] / t['count']:.2f})"
            )
    out.append(f"CPU of every service: {1e3 * total_cpu / n:.0f} ms per interaction")
    if "collector_cpu_seconds" in profile:
        ms = 1e3 * profile["collector_cpu_seconds"] / n
        out.append(f"CPU of the collector (this process): {ms:.0f} ms per interaction")
    return out


class Stages:
    """Where ``afford learn``'s time goes: per stage, its wall time (this client's clock)
    and the CPU the stack spent in it (every live service and its worker processes, the
    difference of two ``stats`` polls), with the services' summed resident memory at its
    end (MiB, workers included)."""

    def __init__(self, session, robot: str):
        from afford.bus import introspect

        self.poll = lambda: introspect.poll(session, robot, 10.0)
        self.rows: list[tuple[str, float, float, float, str]] = []

    def run(self, name: str, fn):
        """``fn()``'s result, its stage measured."""
        before, started = self.poll(), time.monotonic()
        try:
            return fn()
        finally:
            wall = time.monotonic() - started
            after = self.poll()
            cpu: dict[str, float] = {}
            for label, (now, _) in after.items():
                then = before.get(label, (None, 0.0))[0]
                if then is None or then.pid != now.pid:
                    continue
                spent = now.cpu_seconds - then.cpu_seconds
                spent += max(0.0, now.workers_cpu_seconds - then.workers_cpu_seconds)
                cpu[label] = spent
            rss = sum(now.rss_mb + now.workers_rss_mb for now, _ in after.values())
            top = max(cpu, key=cpu.get) if cpu else ""
            self.rows.append((name, wall, sum(cpu.values()), rss, top))

    def lines(self) -> list[str]:
        out = [f"{'stage':<34} {'wall s':>7} {'cpu s':>7} {'rss MiB':>8}  busiest"]
        for name, wall, cpu, rss, top in self.rows:
            out.append(f"{name:<34} {wall:>7.1f} {cpu:>7.1f} {rss:>8.0f}  {top}")
        wall = sum(r[1] for r in self.rows)
        cpu = sum(r[2] for r in self.rows)
        out.append(f"{'total':<34} {wall:>7.1f} {cpu:>7.1f}")
        return out
