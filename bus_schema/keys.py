"""Every key expression on the bus: a function per port the code names by key (the rest
take ``rpc(service)`` or the port's template in the registry).

Convention (YARP port names without the leading slash):
``<robot>/<segment>[/<instance>]/<port>``, robot ``icub`` by default; an unscaled
service has no instance segment (``icub/sim/rpc``), a scaled-out worker has one
(``icub/sim/w2/rpc``). Liveliness tokens are ``<robot>/alive/<service>/<instance>`` with
instance ``main`` when unscaled.
"""

from __future__ import annotations

import re

ROBOT = "icub"
MAIN = "main"

#: Service name (folder under services/, liveliness name) -> key segment of its ports.
SEGMENTS: dict[str, str] = {
    "router": "router",
    "simulator": "sim",
    "kinect": "kinect",
    "calibration": "calibration",
    "perception": "perception",
    "affordance": "affordance",
    "concept": "concept",
    "language": "language",
    "planner": "planner",
    "experiment": "experiment",
    "console": "console",
}

_CHUNK = re.compile(r"^[A-Za-z0-9_.\-]+$")


def check_chunk(value: str, what: str) -> str:
    """Return ``value`` if it is usable as one key segment, else raise ValueError."""
    if not _CHUNK.match(value or ""):
        raise ValueError(f"{what} must be letters, digits, '_', '-' or '.', got {value!r}")
    return value


def _key(segment: str, port: str, robot: str, instance: str | None) -> str:
    parts = [check_chunk(robot, "robot"), segment]
    if instance not in (None, "", MAIN):
        parts.append(check_chunk(instance, "instance"))
    parts.append(port)
    return "/".join(parts)


def service_key(service: str, port: str, robot: str = ROBOT, instance: str | None = None) -> str:
    """Key of ``port`` of ``service`` (a name from SEGMENTS or a test service's own name)."""
    return _key(SEGMENTS.get(service, check_chunk(service, "service")), port, robot, instance)


def rpc(service: str, robot: str = ROBOT, instance: str | None = None) -> str:
    """The RPC port of a service: ``icub/sim/rpc``, ``icub/sim/w2/rpc``."""
    return service_key(service, "rpc", robot, instance)


# --- liveliness (the YARP name server's job) -------------------------------------------


def alive(service: str, instance: str | None = None, robot: str = ROBOT) -> str:
    """Liveliness token of one service instance: ``icub/alive/simulator/main``."""
    return "/".join(
        [
            check_chunk(robot, "robot"),
            "alive",
            check_chunk(service, "service"),
            check_chunk(instance or MAIN, "instance"),
        ]
    )


def alive_all(robot: str = ROBOT, service: str | None = None) -> str:
    """Key expression matching every liveliness token (of one service if given)."""
    which = check_chunk(service, "service") if service else "*"
    return f"{check_chunk(robot, 'robot')}/alive/{which}/*"


def parse_alive(key: str) -> tuple[str, str, str]:
    """``icub/alive/simulator/w2`` -> ("icub", "simulator", "w2")."""
    parts = str(key).split("/")
    if len(parts) != 4 or parts[1] != "alive":
        raise ValueError(f"not a liveliness key: {key!r}")
    return parts[0], parts[2], parts[3]


# --- router ---------------------------------------------------------------------------


def router_rpc(robot: str = ROBOT) -> str:
    """RPC port of the router process (ping, help, info)."""
    return rpc("router", robot)


# --- simulator ------------------------------------------------------------------------


def sim_rpc(robot: str = ROBOT, instance: str | None = None) -> str:
    return rpc("simulator", robot, instance)


def sim_scene(robot: str = ROBOT, instance: str | None = None) -> str:
    return service_key("simulator", "scene", robot, instance)


def sim_state(robot: str = ROBOT, instance: str | None = None) -> str:
    return service_key("simulator", "state", robot, instance)


# --- kinect ---------------------------------------------------------------------------


def kinect_depth(robot: str = ROBOT, instance: str | None = None) -> str:
    return service_key("kinect", "depth", robot, instance)


def kinect_rgb(robot: str = ROBOT, instance: str | None = None) -> str:
    return service_key("kinect", "rgb", robot, instance)


def kinect_info(robot: str = ROBOT, instance: str | None = None) -> str:
    return service_key("kinect", "info", robot, instance)


# --- calibration ----------------------------------------------------------------------


def calibration_transform(robot: str = ROBOT, instance: str | None = None) -> str:
    return service_key("calibration", "transform", robot, instance)


# --- perception -----------------------------------------------------------------------


def perception_objects(robot: str = ROBOT, instance: str | None = None) -> str:
    return service_key("perception", "objects", robot, instance)


# --- learning, language, planning, experiment -----------------------------------------


def language_rpc(robot: str = ROBOT) -> str:
    return rpc("language", robot)


def planner_progress(robot: str = ROBOT) -> str:
    return service_key("planner", "progress", robot)


def experiment_progress(robot: str = ROBOT) -> str:
    return service_key("experiment", "progress", robot)
