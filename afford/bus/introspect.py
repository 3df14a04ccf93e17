"""``afford graph`` (services and the keys between them) and ``afford top`` (per service:
message rates, losses, RPC latency, CPU and memory), like ``rqt_graph`` and ``rostopic hz``
for this stack.

graph: the live services come from liveliness tokens, the keys between them from the port
registry (each port's owner and its declared users); written as Mermaid (GitHub and most
Markdown viewers draw it) or as a self-contained HTML page.
top: every live instance's ``stats`` op, polled twice ``--interval`` seconds apart; rates
are the differences. It subscribes to nothing, so watching does not wake the lazy chain
(the Kinect renders, perception processes frames only for subscribers).
"""

from __future__ import annotations

import html
import time
from pathlib import Path

import zenoh

from bus_schema import keys, registry
from bus_schema.errors import RpcError
from bus_schema.rpc import Stats, StatsReply
from services.common.bus import alive_instances
from services.common.client import call


def edges(services: set[str]) -> list[tuple[str, str, str, str]]:
    """(owner, user, key template, kind) for each port whose owner and user both run."""
    out = []
    for port in registry.all_ports():
        if port.kind == "liveliness" or port.service not in services:
            continue
        for user in port.users:
            if user in services:
                out.append((port.service, user, port.template, port.kind))
    return sorted(out)


def mermaid(instances: list[tuple[str, str]], robot: str) -> str:
    """A Mermaid flowchart: a node per service (its instances), an edge per key."""
    by_service: dict[str, list[str]] = {}
    for service, instance in instances:
        by_service.setdefault(service, []).append(instance)
    lines = ["flowchart LR"]
    for service, names in sorted(by_service.items()):
        lines.append(f'  {_node(service)}["{service}<br/>{", ".join(names)}"]')
    arrows = {"stream": "-->", "queryable": "-.->", "rpc": "==>"}
    for owner, user, template, kind in edges(set(by_service)):
        key = template.replace("{robot}", robot).replace("[/{instance}]", "")
        if kind == "rpc":  # the caller asks the owner
            lines.append(f'  {_node(user)} {arrows[kind]}|"{key}"| {_node(owner)}')
        else:  # data flows from the owner to its readers
            lines.append(f'  {_node(owner)} {arrows[kind]}|"{key}"| {_node(user)}')
    return "\n".join(lines) + "\n"


def _node(service: str) -> str:
    return service.replace("-", "_")


def html_page(instances: list[tuple[str, str]], robot: str) -> str:
    """The graph as an HTML page: the Mermaid drawing (rendered when the page can load
    mermaid.js) and the same edges as a table (readable offline)."""
    rows = "\n".join(
        f"<tr><td>{html.escape(owner)}</td><td>{html.escape(kind)}</td>"
        f"<td><code>{html.escape(template.replace('{robot}', robot))}</code></td>"
        f"<td>{html.escape(user)}</td></tr>"
        for owner, user, template, kind in edges({s for s, _ in instances})
    )
    live = ", ".join(f"{s}/{i}" for s, i in instances)
    return f"""<!doctype html>
<html><head><meta charset="utf-8"><title>afford graph</title>
<script type="module">
import mermaid from "https://cdn.jsdelivr.net/npm/mermaid@11/dist/mermaid.esm.min.mjs";
mermaid.initialize({{startOnLoad: true}});
</script>
<style>body{{font-family:sans-serif}} td,th{{padding:2px 8px;text-align:left}}</style>
</head><body>
<h1>Services and keys</h1>
<p>Live: {html.escape(live)}</p>
<pre class="mermaid">
{html.escape(mermaid(instances, robot))}</pre>
<table><tr><th>owner</th><th>kind</th><th>key</th><th>used by</th></tr>
{rows}
</table></body></html>
"""


def cmd_graph(session: zenoh.Session, robot: str, output: Path | None) -> int:
    instances = alive_instances(session, robot)
    if not instances:
        print("no live services (is the stack up? `afford up`)")
        return 1
    text = html_page(instances, robot) if output and output.suffix == ".html" else None
    text = text or mermaid(instances, robot)
    if output is None:
        print(text, end="")
    else:
        output.write_text(text)
        print(f"wrote {output} ({len(instances)} service instances)")
    return 0


def poll(session: zenoh.Session, robot: str, timeout: float) -> dict[str, tuple]:
    """label -> (StatsReply, round trip ms) of every live instance that answers stats."""
    out = {}
    for service, instance in alive_instances(session, robot):
        key = keys.rpc(service, robot, instance)
        started = time.perf_counter()
        try:
            reply = call(session, key, Stats(), StatsReply, timeout=timeout)
        except RpcError:
            continue  # an instance going down between the token and the call
        out[f"{service}/{instance}"] = (reply, 1e3 * (time.perf_counter() - started))
    return out


def table(before: dict[str, tuple], after: dict[str, tuple]) -> list[str]:
    """One line per instance: CPU %, RSS, RPC/s and mean ms, published and received
    messages/s, messages lost (from header sequence numbers), stats round trip."""
    head = (
        f"{'service':<18} {'cpu%':>5} {'rss_mb':>7} {'thr':>4} {'rpc/s':>6} {'fail':>5}"
        f" {'rpc_ms':>7} {'pub/s':>7} {'recv/s':>7} {'lost':>6} {'rtt_ms':>7}"
    )
    lines = [head]
    for label in sorted(after):
        now, rtt = after[label]
        then = before.get(label, (None, 0.0))[0]
        if then is None or then.pid != now.pid:
            then = now  # restarted between the polls: no rates yet
        dt = max(now.uptime - then.uptime, 1e-9)
        calls = now.rpc_requests - then.rpc_requests
        mean_ms = 1e3 * (now.rpc_seconds - then.rpc_seconds) / calls if calls else 0.0
        pub = sum(now.published.values()) - sum(then.published.values())
        recv = sum(now.received.values()) - sum(then.received.values())
        cpu = 100 * (now.cpu_seconds - then.cpu_seconds) / dt if then is not now else 0.0
        lines.append(
            f"{label:<18} {cpu:>5.0f} {now.rss_mb:>7.0f} {now.threads:>4}"
            f" {calls / dt if then is not now else 0:>6.1f} {now.rpc_failures:>5}"
            f" {mean_ms:>7.2f} {pub / dt if then is not now else 0:>7.1f}"
            f" {recv / dt if then is not now else 0:>7.1f} {sum(now.lost.values()):>6}"
            f" {rtt:>7.1f}"
        )
    return lines


def cmd_top(session: zenoh.Session, robot: str, interval: float, count: int, timeout: float) -> int:
    """Print the table every ``interval`` seconds, ``count`` times (0: until Ctrl-C)."""
    before = poll(session, robot, timeout)
    if not before:
        print("no live services (is the stack up? `afford up`)")
        return 1
    shown = 0
    try:
        while count == 0 or shown < count:
            time.sleep(interval)
            after = poll(session, robot, timeout)
            print("\n".join(table(before, after)), flush=True)
            print()
            before, shown = after, shown + 1
    except KeyboardInterrupt:
        pass
    return 0
