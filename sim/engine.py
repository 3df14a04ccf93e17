"""The seam between the engine-neutral simulation and a physics engine.

Everything in ``sim`` but ``sim.engines`` (the world's bookkeeping, the arm's control, the
behaviors, the tutor, the placements, the clearance checks) reaches physics through the
two protocols here, and nothing else: ``Engine`` (one physics world: the table, the robot,
the objects, stepped at ``DT``) and ``Kinematics`` (a kinematic copy of the robot for the
dry runs). Each engine lives in a room of its own (``sim/engines/<name>/``) and is chosen
by name (``make_engine``; ``AFFORD_ENGINE``). An import-linter contract keeps engine code
out of the neutral part.

Frames and units everywhere: the iCub root frame (x backward, away from the table; y to
the robot's right; z up), metres, radians, quaternions (x, y, z, w). An object's pose is
its centre of mass's, which is the centre of its parts' bounding box (``sim.objects``).
An object is known to an engine by the handle ``add`` returned; a joint or a link of the
robot by its name in ``sim.robot_model``. No handle leaves ``sim``: the world maps them
to the object ids the bus carries.
"""

from __future__ import annotations

import importlib
import os
from typing import Protocol

import numpy as np

from bus_schema.sim import ENGINES, TABLE_TOP, TABLE_X, TABLE_Y  # ENGINES: the contract's names
from sim.objects import ObjectSpec

DT = 1.0 / 240.0  # s: every engine steps its physics at 240 Hz
DEFAULT_ENGINE = "pybullet"
FLOOR_Z = -0.60  # m: the floor's top


def scenery_boxes() -> list[tuple[str, tuple[float, float, float], tuple[float, float, float]]]:
    """(name, full size (m), centre) of each static box every engine builds on a reset:
    the floor and the table (the contract's table: its top at ``TABLE_TOP``)."""
    table = (TABLE_X[1] - TABLE_X[0], TABLE_Y[1] - TABLE_Y[0], 0.03)
    return [
        ("floor", (2.0, 2.0, 0.02), (0.0, 0.0, FLOOR_Z - 0.01)),
        ("table", table, (sum(TABLE_X) / 2, sum(TABLE_Y) / 2, TABLE_TOP - 0.015)),
    ]


class EngineError(ValueError):
    """An engine asked for by a name that is not one, or that cannot load here."""


class Kinematics(Protocol):
    """A kinematic copy of the robot (no physics, no objects): what ``sim.reach`` solves
    the arm's inverse kinematics on. ``side`` is 'r' or 'l'; ``q`` the angles (rad) of the
    torso + arm chain (``sim.robot_model.chain(side)``)."""

    def limits(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """The chain's lower and upper joint limits (rad)."""
        ...

    def tool(self, side: str, q: np.ndarray) -> tuple[np.ndarray, tuple]:
        """The tool frame's position (m) and orientation (x, y, z, w) at ``q``."""
        ...

    def jacobian(self, side: str, q: np.ndarray) -> np.ndarray:
        """The tool frame origin's 6 x 9 Jacobian at ``q``: rows linear (m/rad) then
        angular (rad/rad) velocity in the robot frame, one column per chain joint."""
        ...

    def link_positions(self, side: str, q: np.ndarray, links: list[str]) -> np.ndarray:
        """The positions (m, one row each) of the named links' frames at ``q``."""
        ...

    def close(self) -> None: ...


class Engine(Protocol):
    """One physics world. Not thread-safe: the world serialises access."""

    name: str

    def reset(self, park: dict[str, float]) -> None:
        """Empty the world and build it again: the floor and the table
        (``scenery``), the robot with its joints at ``park`` (name -> angle, the others at
        0) and their motors holding them there."""
        ...

    def scenery(self) -> list[tuple[str, tuple[float, float, float], list[float], list[float]]]:
        """(name, full size (m), position, orientation) of each static box."""
        ...

    def joint_names(self) -> list[str]:
        """The robot's movable joints, in a fixed order."""
        ...

    def joint_limits(self, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper limits (rad, or m for the pads' slides) of the named joints."""
        ...

    def positions(self, names: list[str]) -> np.ndarray:
        """The named joints' measured angles (rad; m for the slides)."""
        ...

    def drive(self, names: list[str], targets, force: float) -> None:
        """Set the named joints' position targets: each joint's motor drives it there
        with at most ``force`` (N m, or N), lagging as a position servo does."""
        ...

    def put(self, names: list[str], angles) -> None:
        """Set the named joints to ``angles`` at once, at rest (kinematically)."""
        ...

    def link_pose(self, link: str) -> tuple[np.ndarray, np.ndarray]:
        """Position and orientation of a robot link's frame now."""
        ...

    def add(self, spec: ObjectSpec, pos, orn) -> int:
        """Create the object ``spec`` with its centre at ``pos`` and orientation ``orn``
        (at rest); returns its handle."""
        ...

    def remove(self, handle: int) -> None: ...

    def set_pose(self, handle: int, pos, orn) -> None:
        """Move an object to ``pos``/``orn`` at once, at rest."""
        ...

    def pose(self, handle: int) -> tuple[np.ndarray, np.ndarray]:
        """The object's centre (m) and orientation (x, y, z, w) now."""
        ...

    def velocity(self, handle: int) -> tuple[tuple[float, float, float], tuple[float, ...]]:
        """The object's linear (m/s) and angular (rad/s) velocity, robot frame."""
        ...

    def aabb(self, handle: int) -> tuple[np.ndarray, np.ndarray]:
        """The axis-aligned box (lo, hi; m) around the object's parts now: each part's
        box (a cylinder's as a box of its diameter and length) turned with it."""
        ...

    def step(self) -> None:
        """Advance the physics by ``DT``."""
        ...

    def near(self, handle: int, distance: float) -> bool:
        """Whether any part of the robot is within ``distance`` (m) of the object."""
        ...

    def hand_contacts(self, handle: int, links: dict[str, str], gap: float) -> dict[str, float]:
        """The summed normal force (N) on each of the robot's ``links`` (link name ->
        the name to report it by) in contact with the object, its surfaces within ``gap``
        (m); a link in contact appears even at 0 N."""
        ...

    def robot_touches(self, handle: int) -> bool:
        """Whether any part of the robot is in contact with the object."""
        ...

    def objects_touch(self, a: int, b: int) -> bool:
        """Whether two objects are in contact."""
        ...

    def hold(self, handle: int, link: str) -> None:
        """Fix the object to the robot's ``link`` where it is now (a closed hand's hold);
        ``release`` undoes it."""
        ...

    def release(self) -> None: ...

    def collide_with_robot(self, handle: int, enable: bool) -> None:
        """Whether the object collides with the robot (a held tool does not)."""
        ...

    def kinematics(self) -> Kinematics:
        """A new kinematic copy of the robot (``Kinematics``)."""
        ...

    def close(self) -> None: ...


def engine_name(name: str | None = None) -> str:
    """The engine to use: ``name``, else ``AFFORD_ENGINE``, else ``DEFAULT_ENGINE``;
    EngineError naming the choices for any other."""
    name = name or os.environ.get("AFFORD_ENGINE", "") or DEFAULT_ENGINE
    if name not in ENGINES:
        raise EngineError(f"engine must be one of {list(ENGINES)}, got {name!r}")
    return name


def _module(name: str | None):
    name = engine_name(name)
    try:
        return importlib.import_module(f"sim.engines.{name}")
    except ImportError as exc:
        raise EngineError(f"engine {name!r} cannot load here: {exc}") from None


def make_engine(name: str | None = None, gui: bool = False) -> Engine:
    """A new engine by name (``engine_name``). The engines are loaded by name, so the
    neutral part of ``sim`` imports none of them."""
    return _module(name).make(gui=gui)


def make_kinematics(name: str | None = None) -> Kinematics:
    """A kinematic copy of the robot on the named engine, without a world."""
    return _module(name).kinematics()
