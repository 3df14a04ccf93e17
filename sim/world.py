"""The deterministic pybullet world: floor, table, the iCub-like upper body, objects.

World frame = the iCub root frame (x backward, away from the table; y to the robot's
right; z up; metres), so poses read off the simulator are already in the robot base frame.
Physics runs at a fixed 240 Hz step; the same seed and the same calls give the same poses,
bit for bit. ``AFFORD_SIM_GUI=1`` opens the pybullet window.
"""

from __future__ import annotations

import collections
import dataclasses
import math
import os

import numpy as np
import pybullet as pb

from bus_schema.sim import TABLE_TOP, TABLE_X, TABLE_Y  # the contract's table: goals use it
from sim import robot_model
from sim.objects import ObjectSpec, create_body
from sim.reach import Reach

DT = 1.0 / 240.0
FLOOR_Z = -0.60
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


class UnknownObject(KeyError):
    """No object with that id in the world."""


@dataclasses.dataclass
class Body:
    """An object in the world: its id, what it was spawned from, pybullet's body id."""

    id: int
    spec: ObjectSpec
    body: int
    radius: float = 0.0  # m: half its bounding box's diagonal as spawned (its points' reach)


class World:
    """One simulated world. Not thread-safe: callers serialise access."""

    def __init__(self, seed: int = 0, gui: bool | None = None):
        gui = os.environ.get("AFFORD_SIM_GUI", "") == "1" if gui is None else gui
        self.client = pb.connect(pb.GUI if gui else pb.DIRECT)
        self.gui = gui
        self.bodies: dict[int, Body] = {}
        self.scenery_colors: dict[str, list[float]] = {}
        self.steps = 0  # physics steps since the world was made: the sim clock
        self.robot = -1
        self._reach: Reach | None = None
        self.held: tuple[int, int] | None = None  # (object id, constraint id) in a hand
        self._quiet: collections.deque[float] = collections.deque(maxlen=round(REST / DT) + 1)
        self.reset(seed)

    # --- set-up -----------------------------------------------------------------------

    def reset(self, seed: int = 0) -> None:
        """Empty the world, rebuild the table and robot; seed the world's random stream.

        The sim clock keeps counting: sim time never goes back, so whoever waits for "a
        Kinect frame of sim time >= t" after a reset is never served one from before it.
        Every loop counts whole steps, so the clock's offset changes nothing in the physics."""
        pb.resetSimulation(physicsClientId=self.client)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=DT,
            numSolverIterations=20,
            deterministicOverlappingPairs=1,
            physicsClientId=self.client,
        )
        pb.setGravity(0, 0, -9.81, physicsClientId=self.client)
        self.rng = np.random.default_rng(seed)
        self.seed = seed
        self.bodies.clear()
        self.shapes: dict = {}  # per spec, its (collision, visual) shapes: freed by the reset
        self.held = None  # resetSimulation removed the constraint with everything else
        self._quiet.clear()
        self._next_id = 1
        self._scenery: list[tuple[str, int, tuple[float, float, float]]] = []
        floor_at = (0.0, 0.0, FLOOR_Z - 0.01)
        self.floor = self._box_body("floor", (2.0, 2.0, 0.02), floor_at, "0.35 0.35 0.4 1")
        tx, ty = sum(TABLE_X) / 2, sum(TABLE_Y) / 2
        size = (TABLE_X[1] - TABLE_X[0], TABLE_Y[1] - TABLE_Y[0], 0.03)
        self.table = self._box_body("table", size, (tx, ty, TABLE_TOP - 0.015), "0.62 0.45 0.3 1")
        # a cloth-covered table: with an object's own 0.6 (pybullet multiplies the two), an
        # object slides on it at a friction coefficient of 0.6
        pb.changeDynamics(self.table, -1, lateralFriction=1.0, physicsClientId=self.client)
        robot_model.write_if_stale()
        self.robot = pb.loadURDF(
            str(robot_model.URDF),
            useFixedBase=True,
            flags=pb.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=self.client,
        )
        self.joints = {
            pb.getJointInfo(self.robot, i, physicsClientId=self.client)[1].decode(): i
            for i in range(pb.getNumJoints(self.robot, physicsClientId=self.client))
        }
        #: the robot's movable joints (name, index), in index order: pybullet's DOF order
        self.movable = [
            (name, j)
            for name, j in self.joints.items()
            if pb.getJointInfo(self.robot, j, physicsClientId=self.client)[2] != pb.JOINT_FIXED
        ]
        self._park_arms()
        for pad in ("r_thumb", "r_fingers", "l_thumb", "l_fingers"):
            pb.changeDynamics(
                self.robot,
                self.joints[f"{pad}_slide"],
                lateralFriction=1.0,
                physicsClientId=self.client,
            )

    def _park_arms(self) -> None:
        """Both arms start parked, raised beside the body (``Reach.park``), the motors
        holding them there."""
        for side in ("r", "l"):
            chain = self.reach.chains[side][0][len(robot_model.TORSO_JOINTS) :]
            q = self.reach.park(side)[len(robot_model.TORSO_JOINTS) :]
            for joint, angle in zip(chain, q, strict=True):
                pb.resetJointState(self.robot, joint, float(angle), physicsClientId=self.client)
            pb.setJointMotorControlArray(
                self.robot, chain, pb.POSITION_CONTROL, targetPositions=[float(a) for a in q],
                forces=[80.0] * len(chain), physicsClientId=self.client,
            )  # fmt: skip

    def _box_body(self, name: str, size, pos, color: str) -> int:
        """A static box (mass 0) that belongs to the scenery."""
        half = [s / 2 for s in size]
        self.scenery_colors[name] = [float(c) for c in color.split()]
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=self.client)
        vis = pb.createVisualShape(
            pb.GEOM_BOX,
            halfExtents=half,
            rgbaColor=[float(c) for c in color.split()],
            physicsClientId=self.client,
        )
        body = pb.createMultiBody(0, col, vis, pos, physicsClientId=self.client)
        self._scenery.append((name, body, tuple(size)))
        return body

    def scenery(self) -> list[tuple[str, int, tuple[float, float, float]]]:
        """(name, body id, full size in m) of each static box: the floor and the table."""
        return list(self._scenery)

    def body_pose(self, body: int) -> tuple[list[float], list[float]]:
        pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=self.client)
        return list(pos), list(orn)

    # --- objects ----------------------------------------------------------------------

    def spawn(
        self, spec: ObjectSpec, x: float, y: float, yaw: float = 0.0, z: float | None = None
    ) -> int:
        """Place ``spec`` resting on the table at (x, y) with ``yaw`` (rad); returns its id."""
        orn = pb.getQuaternionFromEuler((0.0, 0.0, yaw))
        if z is None:
            z = TABLE_TOP + spec.extents[2] / 2 + 0.001 if spec.extents[2] > 0 else TABLE_TOP + 0.2
        body = create_body(self.client, spec, (x, y, z), orn, self.shapes)
        if spec.extents[2] == 0:  # a mesh or URDF of unknown size: drop it onto the table
            lo, _ = pb.getAABB(body, physicsClientId=self.client)
            pos, _ = pb.getBasePositionAndOrientation(body, physicsClientId=self.client)
            pb.resetBasePositionAndOrientation(
                body, (x, y, pos[2] - lo[2] + TABLE_TOP + 0.001), orn, physicsClientId=self.client
            )
        oid = self._next_id
        self._next_id += 1
        lo, hi = pb.getAABB(body, physicsClientId=self.client)
        radius = 0.5 * math.dist(lo, hi)
        self.bodies[oid] = Body(oid, spec, body, radius)
        self._quiet.clear()  # dropped from a millimetre: at rest once stepped to rest
        return oid

    def place(self, oid: int, x: float, y: float, yaw: float = 0.0) -> None:
        """Move an object (upright, at rest) to (x, y) on the table with ``yaw``: what a
        person moving it by hand would do."""
        body = self.get(oid).body
        if self.held is not None and self.held[0] == oid:
            self.release()
        orn = pb.getQuaternionFromEuler((0.0, 0.0, yaw))
        pb.resetBasePositionAndOrientation(body, (x, y, 0.5), orn, physicsClientId=self.client)
        lo, _ = pb.getAABB(body, physicsClientId=self.client)
        z = 0.5 - lo[2] + TABLE_TOP + 0.001
        pb.resetBasePositionAndOrientation(body, (x, y, z), orn, physicsClientId=self.client)
        pb.resetBaseVelocity(body, (0, 0, 0), (0, 0, 0), physicsClientId=self.client)
        self._quiet.clear()

    def remove(self, oid: int) -> None:
        if self.held is not None and self.held[0] == oid:
            self.release()
        pb.removeBody(self.get(oid).body, physicsClientId=self.client)
        del self.bodies[oid]
        self._quiet.clear()  # what it held up may fall

    def get(self, oid: int) -> Body:
        try:
            return self.bodies[oid]
        except KeyError:
            raise UnknownObject(f"no object {oid}; objects: {sorted(self.bodies)}") from None

    def pose(self, oid: int) -> tuple[np.ndarray, np.ndarray]:
        """Position (m) and orientation quaternion (x, y, z, w) of an object."""
        pos, orn = pb.getBasePositionAndOrientation(self.get(oid).body, physicsClientId=self.client)
        return np.array(pos), np.array(orn)

    def aabb(self, oid: int) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = pb.getAABB(self.get(oid).body, physicsClientId=self.client)
        return np.array(lo), np.array(hi)

    # --- the hand's hold ---------------------------------------------------------------

    def hold(self, oid: int, link: int) -> None:
        """Fix object ``oid`` to the robot's link ``link`` where it is now: a closed hand
        holds what it closed on, without slipping (thesis 3.1.2: the grasp closes the hand
        on the object). ``release`` lets go."""
        self.release()
        body = self.get(oid).body
        c = self.client
        state = pb.getLinkState(self.robot, link, computeForwardKinematics=True, physicsClientId=c)
        obj_pos, obj_orn = pb.getBasePositionAndOrientation(body, physicsClientId=c)
        inv_pos, inv_orn = pb.invertTransform(state[4], state[5])
        rel_pos, rel_orn = pb.multiplyTransforms(inv_pos, inv_orn, obj_pos, obj_orn)
        # the link frame is the link's centre of mass frame in pybullet's constraint API
        com_pos, com_orn = state[2], state[3]
        inv_com = pb.invertTransform(com_pos, com_orn)
        frame_pos, frame_orn = pb.multiplyTransforms(*inv_com, rel_pos, rel_orn)
        cid = pb.createConstraint(
            self.robot, link, body, -1, pb.JOINT_FIXED, (0, 0, 0),
            parentFramePosition=frame_pos, childFramePosition=(0, 0, 0),
            parentFrameOrientation=frame_orn, childFrameOrientation=(0, 0, 0, 1),
            physicsClientId=c,
        )  # fmt: skip
        pb.changeConstraint(cid, maxForce=200.0, physicsClientId=c)
        self.held = (oid, cid)
        self._quiet.clear()

    def release(self) -> int | None:
        """Let go of a held object; returns its id (None if the hand held nothing)."""
        if self.held is None:
            return None
        oid, cid = self.held
        pb.removeConstraint(cid, physicsClientId=self.client)
        self.held = None
        self._quiet.clear()
        return oid

    @property
    def reach(self) -> Reach:
        """The IK dry run (``sim.reach``), made on first use."""
        if self._reach is None:
            self._reach = Reach()
        return self._reach

    # --- stepping ---------------------------------------------------------------------

    @property
    def time(self) -> float:
        """Sim time (s): whole physics steps times DT."""
        return self.steps * DT

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            pb.stepSimulation(physicsClientId=self.client)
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
            (vx, vy, vz), (wx, wy, wz) = pb.getBaseVelocity(b.body, physicsClientId=self.client)
            if vx * vx + vy * vy + vz * vz > lin_max or wx * wx + wy * wy + wz * wz > ang_max:
                return False
        return True

    def _fastest(self) -> float:
        """The speed (m/s) of the fastest point of any object now (``REST_SPEED``)."""
        fastest = 0.0
        for b in self.bodies.values():
            (vx, vy, vz), (wx, wy, wz) = pb.getBaseVelocity(b.body, physicsClientId=self.client)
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
        indices = [j for _, j in self.movable]
        states = pb.getJointStates(self.robot, indices, physicsClientId=self.client)
        return {name: s[0] for (name, _), s in zip(self.movable, states, strict=True)}

    def on_table(self, oid: int) -> bool:
        x, y, z = self.pose(oid)[0].tolist()
        inside = TABLE_X[0] <= x <= TABLE_X[1] and TABLE_Y[0] <= y <= TABLE_Y[1]
        return inside and z > TABLE_TOP - 0.02

    def close(self) -> None:
        if self._reach is not None:
            self._reach.close()
        if pb.isConnected(self.client):
            pb.disconnect(self.client)
