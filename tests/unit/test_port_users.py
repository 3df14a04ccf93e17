"""The registry's ``users`` of each port (what `afford graph` draws) against the code: a
service that calls ``keys.<port>(...)`` of another service's port, or one of its ops through
the typed client (``sim.act(...)``, ``self.affordance.predict(...)``), must be a declared
user of it, and a declared user must use it."""

from __future__ import annotations

import re

from bus_schema import registry
from tests.procs import REPO

CALL = re.compile(r"keys\.([a-z]+)_([a-z]+)\(")
OP = re.compile(r"\b([a-z]+)\.([a-z_]+)\(")


def used_by_code() -> dict[str, set[str]]:
    """port name -> the services (and the experiment's collector) whose code calls its key
    function or its ops."""
    owners = {port.name: port.service for port in registry.all_ports()}
    ops = {p.name: set(p.op_names()) for p in registry.all_ports() if p.kind == "rpc"}
    used: dict[str, set[str]] = {}
    users = {
        package.name: sorted(package.glob("*.py"))
        for package in (REPO / "services").iterdir()
        if (package / "__init__.py").exists() and package.name != "common"
    }
    # the experiment is a client, not a service: its collector is what uses the ports
    users["experiment"] = [REPO / "afford" / "experiment" / "collector.py"]
    for user, sources in users.items():
        for source in sources:
            text = source.read_text()
            names = [f"{segment}.{port}" for segment, port in CALL.findall(text)]
            names += [f"{p}.rpc" for p, op in OP.findall(text) if op in ops.get(f"{p}.rpc", ())]
            for name in names:
                if name in owners and owners[name] != user:
                    used.setdefault(name, set()).add(user)
    return used


def test_declared_users_are_the_services_whose_code_uses_the_port():
    used = used_by_code()
    declared = {p.name: set(p.users) for p in registry.all_ports() if p.users}
    assert used == declared
    assert used["kinect.depth"] == {"perception", "console"}  # the scan finds what it should
