"""The deterministic world: floor, table, the iCub-like upper body, objects, on an engine.

World frame = the iCub root frame (x backward, away from the table; y to the robot's
right; z up; metres), so poses read off the simulator are already in the robot base frame.
The physics is the engine's (``sim.engine``: pybullet or MuJoCo, ``AFFORD_ENGINE``) at a
fixed 240 Hz step; this class keeps what is the same on every engine: the objects' ids,
the sim clock, the hold, whether the world is at rest. The same seed and the same calls
give the same poses, bit for bit, on one engine. ``AFFORD_SIM_GUI=1`` opens pybullet's
window.
"""

from __future__ import annotations

import collections
import dataclasses
import math
import os

import numpy as np

from bus_schema.sim import TABLE_TOP, TABLE_X, TABLE_Y  # the contract's table: goals use it
from sim import robot_model
from sim.engine import DT, Engine, make_engine
from sim.geometry import quat_from_euler
from sim.objects import ObjectSpec
from sim.reach import ReachModel

STILL_SPEED = 0.005  # m/s (and 10x in rad/s): below it an object is nearly still
#: m/s: the fastest any point of a resting object may move (its centre's speed plus its
#: spin times its half diagonal). An object truly at rest here moves under 0.4 mm/s (p99
#: over the catalogue, 2 s after it was put down; most under 1e-5).
REST_SPEED = 0.001
#: s: how long every object must have stayed under REST_SPEED, and not sped up, for the
#: world to be at rest. One look is not enough: a tall object rocking on its rim stops for
#: a step at each turn, and one tipping back from near its balance point creeps (a bottle
#: pushed to a 20 degree lean: from 2e-5 m/s, x6 in 0.1 s, before it falls back upright).
#: A hand that went home kinematically would leave it frozen mid-fall.
REST = 0.1
#: m/s: below it the solver's jitter, not a motion: a creep is a speed over it that grows
#: more than REST_GROWTH-fold within REST.
REST_FLOOR, REST_GROWTH = 2e-5, 2.0
SCENERY_COLORS = {"floor": [0.35, 0.35, 0.4, 1.0], "table": [0.62, 0.45, 0.3, 1.0]}


class UnknownObject(KeyError):
    """No object with that id in the world."""


@dataclasses.dataclass
class WorldBody:
    """An object in the world: its id, what it was spawned from, its engine's handle
    (``sim.engine``; it never leaves ``sim``)."""

    id: int
    spec: ObjectSpec
    handle: int
    radius: float = 0.0  # m: half its bounding box's diagonal as spawned (its points' reach)


class World:
    """One simulated world. Not thread-safe: callers serialise access."""

    def __init__(self, seed: int = 0, gui: bool | None = None, engine: str | None = None):
        gui = os.environ.get("AFFORD_SIM_GUI", "") == "1" if gui is None else gui
        self.engine: Engine = make_engine(engine, gui=gui)
        self.gui = gui
        self.bodies: dict[int, WorldBody] = {}
        self.scenery_colors = {k: list(v) for k, v in SCENERY_COLORS.items()}
        self.steps = 0  # physics steps since the world was made: the sim clock
        self._reach: ReachModel | None = None
        self.held: int | None = None  # the object id in a hand
        self._quiet: collections.deque[float] = collections.deque(maxlen=round(REST / DT) + 1)
        self.reset(seed)

    # --- set-up -----------------------------------------------------------------------

    def reset(self, seed: int = 0) -> None:
        """Empty the world, rebuild the table and robot; seed the world's random stream.

        The sim clock keeps counting: sim time never goes back, so whoever waits for "a
        Kinect frame of sim time >= t" after a reset is never served one from before it.
        Every loop counts whole steps, so the clock's offset changes nothing in the physics.
        Both arms start parked, raised beside the body (``ReachModel.park``), the motors holding
        them there."""
        self.rng = np.random.default_rng(seed)
        self.seed = seed
        self.bodies.clear()
        self.held = None
        self._quiet.clear()
        self._next_id = 1
        robot_model.write_if_stale()
        park: dict[str, float] = {}
        for side in ("r", "l"):
            park.update(zip(robot_model.chain(side), self.reach.park(side).tolist(), strict=True))
        self.engine.reset(park)
        #: the robot's movable joints, in the engine's order
        self.movable = self.engine.joint_names()

    def scenery(self) -> list[tuple[str, tuple[float, float, float], list[float], list[float]]]:
        """(name, full size in m, position, orientation) of each static box: the floor and
        the table."""
        return self.engine.scenery()

    # --- objects ----------------------------------------------------------------------

    def spawn(
        self, spec: ObjectSpec, x: float, y: float, yaw: float = 0.0, z: float | None = None
    ) -> int:
        """Place ``spec`` resting on the table at (x, y) with ``yaw`` (rad); returns its id."""
        orn = quat_from_euler((0.0, 0.0, yaw))
        if z is None:
            z = TABLE_TOP + spec.extents[2] / 2 + 0.001 if spec.extents[2] > 0 else TABLE_TOP + 0.2
        handle = self.engine.add(spec, (x, y, z), orn)
        if spec.extents[2] == 0:  # a mesh or URDF of unknown size: drop it onto the table
            lo, _ = self.engine.aabb(handle)
            pos, _ = self.engine.pose(handle)
            self.engine.set_pose(handle, (x, y, pos[2] - lo[2] + TABLE_TOP + 0.001), orn)
        oid = self._next_id
        self._next_id += 1
        lo, hi = self.engine.aabb(handle)
        radius = 0.5 * math.dist(lo, hi)
        self.bodies[oid] = WorldBody(oid, spec, handle, radius)
        self._quiet.clear()  # dropped from a millimetre: at rest once stepped to rest
        return oid

    def place(self, oid: int, x: float, y: float, yaw: float = 0.0) -> None:
        """Move an object (upright, at rest) to (x, y) on the table with ``yaw``: what a
        person moving it by hand would do."""
        handle = self.get(oid).handle
        if self.held == oid:
            self.release()
        orn = quat_from_euler((0.0, 0.0, yaw))
        self.engine.set_pose(handle, (x, y, 0.5), orn)
        lo, _ = self.engine.aabb(handle)
        z = 0.5 - lo[2] + TABLE_TOP + 0.001
        self.engine.set_pose(handle, (x, y, z), orn)
        self._quiet.clear()

    def set_pose(self, oid: int, pos, orn) -> None:
        """Put an object at ``pos``/``orn`` at once, at rest (a tool put into the hand)."""
        self.engine.set_pose(self.get(oid).handle, pos, orn)
        self._quiet.clear()

    def remove(self, oid: int) -> None:
        if self.held == oid:
            self.release()
        self.engine.remove(self.get(oid).handle)
        del self.bodies[oid]
        self._quiet.clear()  # what it held up may fall

    def get(self, oid: int) -> WorldBody:
        try:
            return self.bodies[oid]
        except KeyError:
            raise UnknownObject(f"no object {oid}; objects: {sorted(self.bodies)}") from None

    def pose(self, oid: int) -> tuple[np.ndarray, np.ndarray]:
        """Position (m) and orientation quaternion (x, y, z, w) of an object."""
        return self.engine.pose(self.get(oid).handle)

    def aabb(self, oid: int) -> tuple[np.ndarray, np.ndarray]:
        return self.engine.aabb(self.get(oid).handle)

    # --- contacts -----------------------------------------------------------------------

    def robot_touches(self, oid: int) -> bool:
        """Whether any part of the robot is in contact with the object."""
        return self.engine.robot_touches(self.get(oid).handle)

    def objects_touch(self, a: int, b: int) -> bool:
        """Whether objects ``a`` and ``b`` are in contact."""
        return self.engine.objects_touch(self.get(a).handle, self.get(b).handle)

    def collide_with_robot(self, oid: int, enable: bool) -> None:
        """Whether the object collides with the robot (a tool in the hand does not)."""
        self.engine.collide_with_robot(self.get(oid).handle, enable)

    # --- the hand's hold ---------------------------------------------------------------

    def hold(self, oid: int, link: str) -> None:
        """Fix object ``oid`` to the robot's link ``link`` (a name) where it is now: a
        closed hand holds what it closed on, without slipping (thesis 3.1.2: the grasp
        closes the hand on the object). ``release`` lets go."""
        self.release()
        self.engine.hold(self.get(oid).handle, link)
        self.held = oid
        self._quiet.clear()

    def release(self) -> int | None:
        """Let go of a held object; returns its id (None if the hand held nothing)."""
        if self.held is None:
            return None
        oid = self.held
        self.engine.release()
        self.held = None
        self._quiet.clear()
        return oid

    @property
    def reach(self) -> ReachModel:
        """The IK dry run (``sim.reach``), made on first use."""
        if self._reach is None:
            self._reach = ReachModel(self.engine.kinematics())
        return self._reach

    # --- stepping ---------------------------------------------------------------------

    @property
    def time(self) -> float:
        """Sim time (s): whole physics steps times DT."""
        return self.steps * DT

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self.engine.step()
            self.steps += 1
            speed = self._fastest()
            if speed > REST_SPEED:
                self._quiet.clear()
            else:
                self._quiet.append(speed)

    def advance(self, n: int = 1) -> None:
        """Count ``n`` steps of sim time without stepping the physics: for a world where
        nothing moves but what is moved kinematically (``sim.arm.Arm.free_space``)."""
        self.steps += n

    def still(self, speed: float = STILL_SPEED) -> bool:
        """Whether every object is nearly still now: under ``speed`` m/s and ``10 * speed``
        rad/s. One look: ``resting`` is the test for a world at rest."""
        lin_max, ang_max = speed * speed, 100 * speed * speed
        for b in self.bodies.values():
            (vx, vy, vz), (wx, wy, wz) = self.engine.velocity(b.handle)
            if vx * vx + vy * vy + vz * vz > lin_max or wx * wx + wy * wy + wz * wz > ang_max:
                return False
        return True

    def _fastest(self) -> float:
        """The speed (m/s) of the fastest point of any object now (``REST_SPEED``)."""
        fastest = 0.0
        for b in self.bodies.values():
            (vx, vy, vz), (wx, wy, wz) = self.engine.velocity(b.handle)
            speed = math.sqrt(vx * vx + vy * vy + vz * vz)
            fastest = max(fastest, speed + math.sqrt(wx * wx + wy * wy + wz * wz) * b.radius)
        return fastest

    def resting(self) -> bool:
        """Whether the world is at rest, and so stays unless something touches it: at every
        physics step of the last ``REST`` s no point of any object moved faster than
        ``REST_SPEED``, and none sped up (a creep from a balance point: ``REST_GROWTH``).
        False after a spawn, place, remove, hold or release until stepped to rest."""
        quiet = self._quiet
        if len(quiet) < quiet.maxlen:
            return False
        return quiet[-1] <= max(REST_FLOOR, REST_GROWTH * min(quiet))

    def settle(self, max_time: float = 2.0, tick=None) -> float:
        """Step until the world is at rest (``resting``) or ``max_time`` s have passed;
        returns the time taken.

        tick: a function that makes one physics step (a behavior's, which also samples).
        """
        start, limit = self.steps, round(max_time / DT)
        while self.steps - start < limit:
            for _ in range(8):  # check every 8 steps
                tick() if tick is not None else self.step()
            if self.resting():
                break
        return (self.steps - start) * DT

    def joint_angles(self) -> dict[str, float]:
        """Angle (rad; m for the finger slides) of every movable joint, by name."""
        angles = self.engine.positions(self.movable).tolist()
        return dict(zip(self.movable, angles, strict=True))

    def on_table(self, oid: int) -> bool:
        x, y, z = self.pose(oid)[0].tolist()
        inside = TABLE_X[0] <= x <= TABLE_X[1] and TABLE_Y[0] <= y <= TABLE_Y[1]
        return inside and z > TABLE_TOP - 0.02

    def close(self) -> None:
        if self._reach is not None:
            self._reach.close()
        self.engine.close()
