"""The lists the docs keep by hand name what exists: the ops the README gives each RPC port
are its ops (all of them, beside the common ping/help/stats), every ``afford COMMAND`` the
README and docs/ name is a command, and the service modules point to ``afford rpc KEY help``
rather than list ops that can go stale."""

from __future__ import annotations

import re

import pytest

from afford.cli.commands import COMMANDS
from bus_schema.registry import all_ports
from tests.procs import REPO

COMMON = {"ping", "help", "stats"}
#: README rows: | service | run | `key` (op, op; the store: op, ...) ... |, the key in full
#: or as ``.../rpc`` after the row's first key
ROW_OPS = re.compile(r"`((?:icub/[a-z]+(?:\[/<i>\])?|\.\.\.)/rpc)` \(([^)]*)\)")
FIRST_KEY = re.compile(r"`(icub/[a-z]+(?:\[/<i>\])?)/")


def _ports_by_template() -> dict[str, list[str]]:
    return {
        p.template.replace("{robot}", "icub").replace("[/{instance}]", "[/<i>]"): p.op_names()
        for p in all_ports()
        if p.kind == "rpc"
    }


def readme_ops(text: str) -> dict[str, set[str]]:
    """Per RPC key the README's table names, the ops in the parentheses after it."""
    out = {}
    for line in text.splitlines():
        first = FIRST_KEY.search(line)
        for key, listed in ROW_OPS.findall(line):
            if key.startswith("...") and first:
                key = first.group(1) + "/rpc"
            items = re.split(r"[,;]", listed)
            out[key] = {item.split(":")[-1].split()[0] for item in items if item.strip()}
    return out


def test_the_readme_lists_each_rpc_ports_ops_exactly():
    ports = _ports_by_template()
    listed = readme_ops((REPO / "README.md").read_text())
    assert set(listed) == set(ports), "a port the README's table lacks, or one not there"
    wrong = {}
    for key, ops in listed.items():
        served = set(ports[key])
        if not ops <= served or (served - COMMON) - ops:
            wrong[key] = {
                "not an op": sorted(ops - served),
                "unlisted": sorted(served - COMMON - ops),
            }
    assert not wrong, wrong


def test_a_stale_op_in_the_readme_is_found():
    text = "| x | y | `icub/planner/rpc` (plan, exeucte) | z |"
    assert readme_ops(text) == {"icub/planner/rpc": {"plan", "exeucte"}}
    assert "exeucte" not in _ports_by_template()["icub/planner/rpc"]


def test_every_afford_command_the_docs_name_exists():
    named = set()
    for path in [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]:
        named |= {(path.name, m) for m in re.findall(r"`afford ([a-z][a-z-]*)", path.read_text())}
    assert len(named) > 20  # the docs do name commands
    unknown = sorted((f, c) for f, c in named if c not in COMMANDS)
    assert not unknown, unknown


@pytest.mark.parametrize(
    "service", ["affordance", "concept", "language", "planner", "router", "calibration"]
)
def test_a_services_start_module_points_to_its_ops(service):
    doc = (REPO / "services" / service / "__main__.py").read_text().split('"""')[1]
    assert f"afford rpc icub/{service}/rpc" in " ".join(doc.split()), doc


def test_each_service_readme_names_every_op_of_its_port_and_no_other_call():
    """A service README's row of its RPC port names each op in backticks (``op`` or
    ``op(args)``); every ``name(args)`` there is an op."""
    ports = _ports_by_template()
    missing, unknown, rows = {}, {}, 0
    for readme in sorted((REPO / "services").glob("*/README.md")):
        for line in readme.read_text().splitlines():
            key = re.match(r"\| `(icub/[a-z]+(?:\[/<i>\])?/rpc)` \| RPC \|", line)
            if not key:
                continue
            rows += 1
            served = set(ports[key.group(1)])
            named = set(re.findall(r"`([a-z_]+)(?:\(|`)", line))
            calls = set(re.findall(r"`([a-z_]+)\(", line))
            if served - COMMON - named:
                missing[readme.parent.name] = sorted(served - COMMON - named)
            if calls - served:
                unknown[readme.parent.name] = sorted(calls - served)
    assert rows >= 10  # each service with an RPC port has its row
    assert not missing and not unknown, (missing, unknown)
