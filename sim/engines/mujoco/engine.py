"""The world and the kinematic copy on MuJoCo (``sim.engine``'s protocols).

The model is made with ``MjSpec`` (``sim.engines.mujoco.model``: what matches pybullet
and why). A spawn, a removal, a hold and a tool's collision change add to or edit the spec
and recompile it, the state carried over (``MjSpec.recompile``); everything else is the
compiled model and its data. Single-threaded and with no randomness, so the same calls
give the same poses bit for bit. No rendering and no GL.
"""

from __future__ import annotations

import logging

import mujoco
import numpy as np

from sim import robot_model
from sim.engine import EngineError
from sim.engines.mujoco import model as mm
from sim.objects import ObjectSpec, parts

log = logging.getLogger("afford.sim.mujoco")


def _warn(message: str) -> None:
    """MuJoCo's warnings into the log (not into a MUJOCO_LOG.TXT in the working folder)."""
    log.warning("mujoco: %s", message.strip())


mujoco.set_mju_user_warning(_warn)


class MujocoEngine:
    name = "mujoco"

    def __init__(self, gui: bool = False):
        if gui:
            raise EngineError("the MuJoCo engine has no window here (AFFORD_SIM_GUI is pybullet's)")
        self.spec: mujoco.MjSpec | None = None
        self.model: mujoco.MjModel | None = None
        self.data: mujoco.MjData | None = None
        self._next = 1

    # --- set-up -------------------------------------------------------------------------

    def reset(self, park: dict[str, float]) -> None:
        self.spec = mm.world_spec()
        self.objects: dict[int, dict] = {}  # handle -> name, spec, parts, vertices, damping
        self.held: int | None = None
        self._next = 1
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        self._index()
        names = self.joint_names()
        self.targets = np.zeros(len(names))
        self.force = np.array([self.model.actuator_forcerange[i][1] for i in range(len(names))])
        self.driven = np.zeros(len(names), dtype=bool)
        angles = [float(park.get(n, 0.0)) for n in names]
        self.put(names, angles)
        torso = {n for n, *_ in robot_model.TORSO_JOINTS}
        arms = [n for n in names if n in park and n not in torso]  # as pybullet's reset
        self.drive(arms, [park[n] for n in arms], 80.0)

    def _index(self) -> None:
        """Names to addresses in the compiled model (again after every recompile)."""
        m = self.model
        self.joint_list = [m.joint(i).name for i in range(m.njnt) if m.jnt_type[i] != 0]
        self.qadr = {n: int(m.jnt_qposadr[m.joint(n).id]) for n in self.joint_list}
        self.vadr = {n: int(m.jnt_dofadr[m.joint(n).id]) for n in self.joint_list}
        self.act = {n: m.actuator(f"servo_{n}").id for n in self.joint_list}
        self.link_id = {m.body(i).name: i for i in range(m.nbody)}
        self.robot_bodies = {i for n, i in self.link_id.items() if i and not n.startswith("obj")}
        self.robot_geoms = np.array(
            [g for g in range(m.ngeom) if m.geom_bodyid[g] in self.robot_bodies], dtype=int
        )
        self.body_of = {h: m.body(o["name"]).id for h, o in self.objects.items()}
        self.handle_of = {b: h for h, b in self.body_of.items()}
        self.geoms_of = {
            h: [g for g in range(m.ngeom) if m.geom_bodyid[g] == b] for h, b in self.body_of.items()
        }
        self.addr = {}  # handle -> its free joint's first qpos and first dof address
        for h, o in self.objects.items():
            j = m.body_jntadr[self.body_of[h]]
            self.addr[h] = int(m.jnt_qposadr[j]), int(m.jnt_dofadr[j])
            m.dof_damping[self.addr[h][1] : self.addr[h][1] + 6] = o["damping"]
        self.joint_qpos = np.array([self.qadr[n] for n in self.joint_list])
        self.joint_act = np.array([self.act[n] for n in self.joint_list])
        self.hold_id = m.equality("hold").id

    def _recompile(self) -> None:
        self.model, self.data = self.spec.recompile(self.model, self.data)
        self._index()
        # the servos' force limits are the last commands', not the spec's
        for k, name in enumerate(self.joint_list):
            self.model.actuator_forcerange[self.act[name]] = (-self.force[k], self.force[k])
        mujoco.mj_forward(self.model, self.data)

    def scenery(self):
        out = []
        for name in ("floor", "table"):
            g = self.model.geom(name)
            out.append((name, tuple(float(2 * s) for s in g.size), list(map(float, g.pos)),
                        mm.xyzw(g.quat).tolist()))  # fmt: skip
        return out

    # --- the robot ----------------------------------------------------------------------

    def joint_names(self) -> list[str]:
        return list(self.joint_list)

    def joint_limits(self, names):
        m = self.model
        ranges = np.array([m.jnt_range[m.joint(n).id] for n in names])
        return ranges[:, 0].copy(), ranges[:, 1].copy()

    def positions(self, names) -> np.ndarray:
        return np.array([self.data.qpos[self.qadr[n]] for n in names])

    def drive(self, names, targets, force: float) -> None:
        index = {n: k for k, n in enumerate(self.joint_list)}
        for name, target in zip(names, targets, strict=True):
            k = index[name]
            self.targets[k], self.force[k], self.driven[k] = float(target), float(force), True
            self.model.actuator_forcerange[self.act[name]] = (-float(force), float(force))

    def put(self, names, angles) -> None:
        for name, angle in zip(names, angles, strict=True):
            self.data.qpos[self.qadr[name]] = float(angle)
            self.data.qvel[self.vadr[name]] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def link_pose(self, link: str):
        b = self.link_id[link]
        return self.data.xpos[b].copy(), mm.xyzw(self.data.xquat[b])

    # --- objects ------------------------------------------------------------------------

    def add(self, spec: ObjectSpec, pos, orn) -> int:
        handle = self._next
        name = f"obj{handle}"
        body = mm.add_object(self.spec, name, spec, pos, orn)
        shape_parts = parts(spec)
        vertices = None
        if spec.shape == "mesh":  # its box comes from its vertices, turned with it
            vertices = mm.mesh_vertices(shape_parts[0].path, shape_parts[0].dims[0])
        self.objects[handle] = {
            "name": name, "spec": spec, "parts": shape_parts, "vertices": vertices,
            "damping": np.array(mm.damping(list(body.inertia), spec.mass)),
        }  # fmt: skip
        self._next += 1
        try:
            self._recompile()
        except Exception:
            self.spec.delete(body)
            del self.objects[handle]
            self._recompile()
            raise
        return handle

    def remove(self, handle: int) -> None:
        if self.held == handle:
            self.release()
        body = self.spec.body(self.objects[handle]["name"])
        self.spec.delete(body)
        del self.objects[handle]
        self._recompile()

    def set_pose(self, handle: int, pos, orn) -> None:
        q, v = self.addr[handle]
        self.data.qpos[q : q + 3] = [float(p) for p in pos]
        self.data.qpos[q + 3 : q + 7] = mm.wxyz(orn)
        self.data.qvel[v : v + 6] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def pose(self, handle: int):
        q, _ = self.addr[handle]
        return self.data.qpos[q : q + 3].copy(), mm.xyzw(self.data.qpos[q + 3 : q + 7])

    def velocity(self, handle: int):
        _, v = self.addr[handle]
        lin = tuple(float(x) for x in self.data.qvel[v : v + 3])
        # the free joint's angular velocity is in the body's frame: turn it into the world's
        b = self.body_of[handle]
        ang = self.data.xmat[b].reshape(3, 3) @ self.data.qvel[v + 3 : v + 6]
        return lin, tuple(float(x) for x in ang)

    def aabb(self, handle: int):
        """Each part boxed and turned with the body, as pybullet's getAABB does."""
        obj = self.objects[handle]
        b = self.body_of[handle]
        rot = self.data.xmat[b].reshape(3, 3)
        pos = self.data.xpos[b]
        if obj["vertices"] is not None:
            v = obj["vertices"] @ rot.T + pos
            return v.min(axis=0), v.max(axis=0)
        lows, highs = [], []
        for part in obj["parts"]:
            centre = pos + rot @ np.asarray(part.pos)
            turn = np.abs(rot @ mm.quat_matrix(part.orn))
            reach = turn @ mm.part_half(part, obj["spec"])
            lows.append(centre - reach)
            highs.append(centre + reach)
        return np.min(lows, axis=0), np.max(highs, axis=0)

    def step(self) -> None:
        m, d = self.model, self.data
        error = mm.POSITION_GAIN * (self.targets - d.qpos[self.joint_qpos])
        # an undriven joint's motor holds its velocity at 0
        d.ctrl[self.joint_act] = np.where(self.driven, error, 0.0)
        self._quadratic_damping()
        mujoco.mj_step(m, d)

    def _quadratic_damping(self) -> None:
        """The quadratic part of pybullet's damping of a free body (its linear part is
        the free joint's damping): -k m v |v| and -k I w |w| (``sim.engines.mujoco.model``)."""
        d = self.data
        for handle, obj in self.objects.items():
            _, v = self.addr[handle]
            lin, ang = d.qvel[v : v + 3], d.qvel[v + 3 : v + 6]
            d.qfrc_applied[v : v + 3] = -obj["damping"][:3] * lin * np.sqrt(lin @ lin)
            d.qfrc_applied[v + 3 : v + 6] = -obj["damping"][3:] * ang * np.sqrt(ang @ ang)

    # --- contacts -----------------------------------------------------------------------

    def _contacts(self, handle: int):
        """(other body, distance, contact index) of every contact of the object's geoms."""
        d, m = self.data, self.model
        mine = self.body_of[handle]
        for i in range(d.ncon):
            c = d.contact[i]
            b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
            if b1 == mine:
                yield b2, c.dist, i
            elif b2 == mine:
                yield b1, c.dist, i

    def near(self, handle: int, distance: float) -> bool:
        """By ``mj_geomDistance`` between each robot geom and each of the object's, those
        whose bounding spheres come within ``distance`` first."""
        m, d = self.model, self.data
        xpos, rbound = d.geom_xpos, m.geom_rbound
        for g in self.geoms_of[handle]:
            gaps = np.linalg.norm(xpos[self.robot_geoms] - xpos[g], axis=1)
            close = self.robot_geoms[gaps - rbound[self.robot_geoms] - rbound[g] < distance]
            for r in close:
                if mujoco.mj_geomDistance(m, d, int(r), int(g), distance, None) < distance:
                    return True
        return False

    def hand_contacts(self, handle: int, links: dict[str, str], gap: float) -> dict[str, float]:
        by_body = {self.link_id[name]: label for name, label in links.items()}
        forces: dict[str, float] = {}
        wrench = np.zeros(6)
        for b, dist, i in self._contacts(handle):
            label = by_body.get(int(b))
            if label is not None and dist <= gap:
                mujoco.mj_contactForce(self.model, self.data, i, wrench)
                forces[label] = forces.get(label, 0.0) + float(wrench[0])
        return forces

    def robot_touches(self, handle: int) -> bool:
        return any(b in self.robot_bodies and dist <= 0.0 for b, dist, _ in self._contacts(handle))

    def objects_touch(self, a: int, b: int) -> bool:
        other = self.body_of[b]
        return any(body == other and dist <= 0.0 for body, dist, _ in self._contacts(a))

    def hold(self, handle: int, link: str) -> None:
        d = self.data
        lb, ob = self.link_id[link], self.body_of[handle]
        # the object's pose in the link's frame, now
        inv_q = np.zeros(4)
        mujoco.mju_negQuat(inv_q, d.xquat[lb])
        rel_pos = np.zeros(3)
        mujoco.mju_rotVecQuat(rel_pos, d.xpos[ob] - d.xpos[lb], inv_q)
        rel_q = np.zeros(4)
        mujoco.mju_mulQuat(rel_q, inv_q, d.xquat[ob])
        weld = self.spec.equality("hold")
        weld.name1, weld.name2 = link, self.objects[handle]["name"]
        weld.data = np.concatenate([[0.0, 0.0, 0.0], rel_pos, rel_q, [1.0, 0.0]])
        weld.active = True
        self.held = handle
        self._recompile()
        self.data.eq_active[self.hold_id] = 1

    def release(self) -> None:
        if self.held is None:
            return
        weld = self.spec.equality("hold")
        weld.active = False
        weld.name1, weld.name2 = robot_model.tool_link("r"), "world"
        self.held = None
        self._recompile()
        self.data.eq_active[self.hold_id] = 0

    def collide_with_robot(self, handle: int, enable: bool) -> None:
        kind = mm.OBJECT_TYPE if enable else mm.TOOL_TYPE
        for geom in self.spec.body(self.objects[handle]["name"]).geoms:
            geom.contype = kind
            geom.conaffinity = mm.OBJECT_AFFINITY if enable else mm.OBJECT_TYPE
        self._recompile()

    def kinematics(self) -> MujocoKinematics:
        return MujocoKinematics()

    def close(self) -> None:
        self.model = self.data = self.spec = None


class MujocoKinematics:
    """The robot alone in a MuJoCo model of its own, no physics: forward kinematics by
    ``mj_kinematics``, the tool's Jacobian by ``mj_jacBody`` (analytic, as pybullet's)."""

    def __init__(self) -> None:
        self.model = mm.robot_spec().compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.chains = {}
        for side in ("r", "l"):
            joints = [m.joint(n).id for n in robot_model.chain(side)]
            self.chains[side] = (
                [int(m.jnt_qposadr[j]) for j in joints],
                [int(m.jnt_dofadr[j]) for j in joints],
                m.jnt_range[joints, 0].copy(),
                m.jnt_range[joints, 1].copy(),
                m.body(robot_model.tool_link(side)).id,
            )
        self._jacp = np.zeros((3, m.nv))
        self._jacr = np.zeros((3, m.nv))

    def limits(self, side: str):
        return self.chains[side][2], self.chains[side][3]

    def _set(self, side: str, q) -> None:
        qadr = self.chains[side][0]
        if len(q) != len(qadr):
            raise ValueError(f"q must have {len(qadr)} angles, got {len(q)}")
        self.data.qpos[:] = 0.0
        self.data.qpos[qadr] = np.asarray(q, dtype=float)
        mujoco.mj_kinematics(self.model, self.data)

    def tool(self, side: str, q):
        self._set(side, q)
        b = self.chains[side][4]
        return self.data.xpos[b].copy(), tuple(mm.xyzw(self.data.xquat[b]).tolist())

    def jacobian(self, side: str, q) -> np.ndarray:
        self._set(side, q)
        mujoco.mj_comPos(self.model, self.data)
        _, dofs, _, _, b = self.chains[side]
        mujoco.mj_jacBody(self.model, self.data, self._jacp, self._jacr, b)
        return np.vstack([self._jacp[:, dofs], self._jacr[:, dofs]])

    def link_positions(self, side: str, q, links) -> np.ndarray:
        self._set(side, q)
        return np.array([self.data.xpos[self.model.body(n).id] for n in links])

    def close(self) -> None:
        self.model = self.data = None
