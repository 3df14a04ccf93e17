"""The registry's ``users`` of each port (what `afford graph` draws) against the code: a
service that calls ``keys.<port>(...)`` of another service's port must be a declared user
of it, and a declared user must use it."""

from __future__ import annotations

import re

from bus_schema import registry
from tests.procs import REPO

CALL = re.compile(r"keys\.([a-z]+)_([a-z]+)\(")


def used_by_code() -> dict[str, set[str]]:
    """port name -> the services whose package calls its key function."""
    owners = {port.name: port.service for port in registry.all_ports()}
    used: dict[str, set[str]] = {}
    for package in (REPO / "services").iterdir():
        if not (package / "__init__.py").exists() or package.name == "common":
            continue
        for source in package.glob("*.py"):
            for segment, port in CALL.findall(source.read_text()):
                name = f"{segment}.{port}"
                if name in owners and owners[name] != package.name:
                    used.setdefault(name, set()).add(package.name)
    return used


def test_declared_users_are_the_services_whose_code_uses_the_port():
    used = used_by_code()
    declared = {p.name: set(p.users) for p in registry.all_ports() if p.users}
    assert used == declared
    assert used["kinect.depth"] == {"perception"}  # the scan finds what it should
