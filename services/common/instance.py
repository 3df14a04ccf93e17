"""``AFFORD_INSTANCE=auto``: a worker service picks its instance name itself, so that
replicas started with identical settings (``docker compose up --scale simulator=2
--scale kinect=2 ...``) become whole workers without a coordinator.

The simulator takes ``main`` when no simulator holds it, else a fresh name (``s`` and six
hex digits). The Kinect, calibration and perception each pair with a simulator instance
that has none of their kind yet. Either way the name is claimed with a liveliness token
``<robot>/claim/<service>/<name>/<nonce>`` held for the life of the process: a name with a
claim on it is taken; of claims made at once, the smallest nonce wins and the others try
the next name.
"""

from __future__ import annotations

import dataclasses
import logging
import os
import time

import zenoh

from services.common.bus import alive_instances
from services.common.config import ServiceConfig

AUTO = "auto"
SETTLE = 0.5  # seconds for concurrent claims to be seen by everyone
log = logging.getLogger("afford.instance")


def _claims(session: zenoh.Session, robot: str, service: str, name: str) -> list[str]:
    """The nonces of the live claims on ``name``."""
    found = set()
    for reply in session.liveliness().get(f"{robot}/claim/{service}/{name}/*", timeout=1.0):
        if reply.ok is not None:
            found.add(str(reply.ok.key_expr).rsplit("/", 1)[1])
    return sorted(found)


def _try(session: zenoh.Session, robot: str, service: str, name: str, taken: set[str]):
    """Claim ``name``; the held token, or None if someone else has it."""
    if name in taken or _claims(session, robot, service, name):
        return None
    nonce = os.urandom(8).hex()
    token = session.liveliness().declare_token(f"{robot}/claim/{service}/{name}/{nonce}")
    time.sleep(SETTLE)
    if min(_claims(session, robot, service, name)) == nonce:
        return token
    token.undeclare()
    return None


def resolve(session: zenoh.Session, service: str, config: ServiceConfig, timeout: float = 120):
    """``config`` with its instance chosen when it is ``auto``, and the claim token to hold
    (None when nothing was claimed)."""
    if config.instance != AUTO:
        return config, None
    robot = config.robot
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        alive = alive_instances(session, robot, timeout=1.0)
        taken = {i for s, i in alive if s == service}
        if service == "simulator":
            candidates = ["main", f"s{os.urandom(3).hex()}"]
        else:  # pair with a simulator that has none of this service yet
            candidates = [i for s, i in alive if s == "simulator"]
        for name in candidates:
            token = _try(session, robot, service, name, taken)
            if token is not None:
                log.info("instance: %s (auto)", name)
                instance = None if name == "main" else name
                return dataclasses.replace(config, instance=instance), token
        time.sleep(1.0)  # no free simulator yet
    raise SystemExit(f"{service}: no simulator instance to pair with within {timeout:g} s")
