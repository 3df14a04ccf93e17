"""The world and the kinematic copy on pybullet (``sim.engine``'s protocols).

Physics at the seam's fixed 240 Hz, 20 solver iterations, deterministic overlapping pairs:
the same calls give the same poses, bit for bit. Friction: pybullet multiplies the two
bodies' coefficients; the table's 1.0 and the pads' 1.0 leave an object's own. The robot
is loaded from the URDF with its inertias; its links do not collide with each other
(pybullet's default without URDF_USE_SELF_COLLISION). The joints' motors are pybullet's
position control (its constraint-based servo, position gain 0.1, velocity gain 1).
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from sim import robot_model
from sim.engine import DT, scenery_boxes
from sim.engines.pybullet.bodies import create_body
from sim.objects import ObjectSpec


class PybulletEngine:
    name = "pybullet"

    def __init__(self, gui: bool = False):
        self.client = pb.connect(pb.GUI if gui else pb.DIRECT)
        self.robot = -1
        self.shapes: dict = {}
        self.held: int | None = None  # the hold's constraint id
        self._scenery: list[tuple[str, tuple[float, float, float], int]] = []

    # --- set-up -------------------------------------------------------------------------

    def reset(self, park: dict[str, float]) -> None:
        c = self.client
        pb.resetSimulation(physicsClientId=c)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=DT, numSolverIterations=20, deterministicOverlappingPairs=1,
            physicsClientId=c,
        )  # fmt: skip
        pb.setGravity(0, 0, -9.81, physicsClientId=c)
        self.shapes = {}  # per spec, its (collision, visual) shapes: freed by the reset
        self.held = None  # resetSimulation removed the constraint with everything else
        self._scenery = []
        boxes = {name: self._box_body(name, size, pos) for name, size, pos in scenery_boxes()}
        # a cloth-covered table: with an object's own 0.6 (pybullet multiplies the two), an
        # object slides on it at a friction coefficient of 0.6
        pb.changeDynamics(boxes["table"], -1, lateralFriction=1.0, physicsClientId=c)
        robot_model.write_if_stale()
        self.robot = pb.loadURDF(
            str(robot_model.URDF), useFixedBase=True, flags=pb.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=c,
        )  # fmt: skip
        count = pb.getNumJoints(self.robot, physicsClientId=c)
        info = [pb.getJointInfo(self.robot, i, physicsClientId=c) for i in range(count)]
        #: joint name -> index (= its child link's index), and link name -> index
        self.joints = {i[1].decode(): i[0] for i in info}
        self.links = {i[12].decode(): i[0] for i in info}
        self.limits = {i[1].decode(): (i[8], i[9]) for i in info}
        self.movable = [i[1].decode() for i in info if i[2] != pb.JOINT_FIXED]
        for side in ("r", "l"):  # both arms parked, the motors holding them there
            chain = robot_model.chain(side)[len(robot_model.TORSO_JOINTS) :]
            for name in chain:
                pb.resetJointState(self.robot, self.joints[name], float(park[name]),
                                   physicsClientId=c)  # fmt: skip
            self.drive(chain, [park[n] for n in chain], 80.0)
        for pad in robot_model.pads("r") + robot_model.pads("l"):
            pb.changeDynamics(self.robot, self.joints[pad], lateralFriction=1.0, physicsClientId=c)

    def _box_body(self, name: str, size, pos) -> int:
        """A static box (mass 0) that belongs to the scenery."""
        half = [s / 2 for s in size]
        c = self.client
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=c)
        vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=c)
        body = pb.createMultiBody(0, col, vis, pos, physicsClientId=c)
        self._scenery.append((name, tuple(size), body))
        return body

    def scenery(self):
        out = []
        for name, size, body in self._scenery:
            pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=self.client)
            out.append((name, size, list(pos), list(orn)))
        return out

    # --- the robot ----------------------------------------------------------------------

    def joint_names(self) -> list[str]:
        return list(self.movable)

    def joint_limits(self, names):
        return (np.array([self.limits[n][0] for n in names]),
                np.array([self.limits[n][1] for n in names]))  # fmt: skip

    def positions(self, names) -> np.ndarray:
        states = pb.getJointStates(
            self.robot, [self.joints[n] for n in names], physicsClientId=self.client
        )
        return np.array([s[0] for s in states])

    def drive(self, names, targets, force: float) -> None:
        pb.setJointMotorControlArray(
            self.robot, [self.joints[n] for n in names], pb.POSITION_CONTROL,
            targetPositions=[float(a) for a in targets], forces=[float(force)] * len(names),
            physicsClientId=self.client,
        )  # fmt: skip

    def put(self, names, angles) -> None:
        pb.resetJointStatesMultiDof(
            self.robot, [self.joints[n] for n in names], [[float(a)] for a in angles],
            [[0.0]] * len(names), physicsClientId=self.client,
        )  # fmt: skip

    def link_pose(self, link: str):
        st = pb.getLinkState(
            self.robot, self.links[link], computeForwardKinematics=True,
            physicsClientId=self.client,
        )  # fmt: skip
        return np.array(st[4]), np.array(st[5])

    # --- objects ------------------------------------------------------------------------

    def add(self, spec: ObjectSpec, pos, orn) -> int:
        return create_body(self.client, spec, pos, orn, self.shapes)

    def remove(self, handle: int) -> None:
        pb.removeBody(handle, physicsClientId=self.client)

    def set_pose(self, handle: int, pos, orn) -> None:
        c = self.client
        pb.resetBasePositionAndOrientation(handle, list(pos), list(orn), physicsClientId=c)
        pb.resetBaseVelocity(handle, (0, 0, 0), (0, 0, 0), physicsClientId=c)

    def pose(self, handle: int):
        pos, orn = pb.getBasePositionAndOrientation(handle, physicsClientId=self.client)
        return np.array(pos), np.array(orn)

    def velocity(self, handle: int):
        return pb.getBaseVelocity(handle, physicsClientId=self.client)

    def aabb(self, handle: int):
        lo, hi = pb.getAABB(handle, physicsClientId=self.client)
        return np.array(lo), np.array(hi)

    def step(self) -> None:
        pb.stepSimulation(physicsClientId=self.client)

    # --- contacts -----------------------------------------------------------------------

    def near(self, handle: int, distance: float) -> bool:
        return bool(pb.getClosestPoints(self.robot, handle, distance, physicsClientId=self.client))

    def hand_contacts(self, handle: int, links: dict[str, str], gap: float) -> dict[str, float]:
        by_index = {self.links[name]: label for name, label in links.items()}
        forces: dict[str, float] = {}
        for cp in pb.getContactPoints(self.robot, handle, physicsClientId=self.client):
            label = by_index.get(cp[3])
            if label is not None and cp[8] <= gap:
                forces[label] = forces.get(label, 0.0) + cp[9]
        return forces

    def robot_touches(self, handle: int) -> bool:
        return bool(pb.getContactPoints(self.robot, handle, physicsClientId=self.client))

    def objects_touch(self, a: int, b: int) -> bool:
        return bool(pb.getContactPoints(a, b, physicsClientId=self.client))

    def hold(self, handle: int, link: str) -> None:
        c = self.client
        state = pb.getLinkState(self.robot, self.links[link], computeForwardKinematics=True,
                                physicsClientId=c)  # fmt: skip
        obj_pos, obj_orn = pb.getBasePositionAndOrientation(handle, physicsClientId=c)
        inv_pos, inv_orn = pb.invertTransform(state[4], state[5])
        rel_pos, rel_orn = pb.multiplyTransforms(inv_pos, inv_orn, obj_pos, obj_orn)
        # the link frame is the link's centre of mass frame in pybullet's constraint API
        inv_com = pb.invertTransform(state[2], state[3])
        frame_pos, frame_orn = pb.multiplyTransforms(*inv_com, rel_pos, rel_orn)
        cid = pb.createConstraint(
            self.robot, self.links[link], handle, -1, pb.JOINT_FIXED, (0, 0, 0),
            parentFramePosition=frame_pos, childFramePosition=(0, 0, 0),
            parentFrameOrientation=frame_orn, childFrameOrientation=(0, 0, 0, 1),
            physicsClientId=c,
        )  # fmt: skip
        pb.changeConstraint(cid, maxForce=200.0, physicsClientId=c)
        self.held = cid

    def release(self) -> None:
        if self.held is not None:
            pb.removeConstraint(self.held, physicsClientId=self.client)
            self.held = None

    def collide_with_robot(self, handle: int, enable: bool) -> None:
        c = self.client
        for link in range(-1, pb.getNumJoints(self.robot, physicsClientId=c)):
            pb.setCollisionFilterPair(self.robot, handle, link, -1, int(enable),
                                      physicsClientId=c)  # fmt: skip

    def kinematics(self) -> PybulletKinematics:
        return PybulletKinematics()

    def close(self) -> None:
        if pb.isConnected(self.client):
            pb.disconnect(self.client)


class PybulletKinematics:
    """The robot alone in a pybullet client of its own, no physics: forward kinematics by
    ``getLinkState``, the Jacobian by ``calculateJacobian``."""

    def __init__(self) -> None:
        self.client = c = pb.connect(pb.DIRECT)
        robot_model.write_if_stale()
        self.robot = pb.loadURDF(str(robot_model.URDF), useFixedBase=True, physicsClientId=c)
        count = pb.getNumJoints(self.robot, physicsClientId=c)
        info = [pb.getJointInfo(self.robot, i, physicsClientId=c) for i in range(count)]
        joints = {i[1].decode(): i[0] for i in info}
        self.links = {i[12].decode(): i[0] for i in info}
        movable = [i[0] for i in info if i[2] != pb.JOINT_FIXED]
        self.dofs = len(movable)
        self.chains = {}
        for side in ("r", "l"):
            chain = [joints[n] for n in robot_model.chain(side)]
            self.chains[side] = (
                chain,
                [movable.index(j) for j in chain],
                np.array([info[j][8] for j in chain]),
                np.array([info[j][9] for j in chain]),
                self.links[robot_model.tool_link(side)],
            )

    def limits(self, side: str):
        return self.chains[side][2], self.chains[side][3]

    def _set(self, side: str, q) -> None:
        chain = self.chains[side][0]
        if len(q) != len(chain):
            raise ValueError(f"q must have {len(chain)} angles, got {len(q)}")
        # one call for the chain (nine resetJointState calls cost six times as much)
        pb.resetJointStatesMultiDof(self.robot, chain, [[float(v)] for v in q],
                                    physicsClientId=self.client)  # fmt: skip

    def tool(self, side: str, q):
        self._set(side, q)
        state = pb.getLinkState(self.robot, self.chains[side][4], computeForwardKinematics=True,
                                physicsClientId=self.client)  # fmt: skip
        return np.array(state[4]), state[5]

    def jacobian(self, side: str, q) -> np.ndarray:
        _, columns, _, _, tool = self.chains[side]
        q_all = [0.0] * self.dofs
        for k, v in zip(columns, q, strict=True):
            q_all[k] = float(v)
        zeros = [0.0] * self.dofs
        lin, ang = pb.calculateJacobian(
            self.robot, tool, [0, 0, 0], q_all, zeros, zeros, physicsClientId=self.client
        )
        return np.array((*lin, *ang))[:, columns]

    def link_positions(self, side: str, q, links) -> np.ndarray:
        self._set(side, q)
        return np.array([
            pb.getLinkState(self.robot, self.links[name], computeForwardKinematics=True,
                            physicsClientId=self.client)[4]
            for name in links
        ])  # fmt: skip

    def close(self) -> None:
        if pb.isConnected(self.client):
            pb.disconnect(self.client)
