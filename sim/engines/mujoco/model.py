"""The MuJoCo model of the world, built with ``MjSpec``: the robot from the same URDF the
pybullet engine loads, the floor and the table, and each object from its parts.

How it matches pybullet's defaults (each a choice, fixed before any label was compared):

- **Inertias**: the robot's from the URDF (pybullet loads it with
  URDF_USE_INERTIA_FROM_FILE; MuJoCo's URDF importer uses the file's when given). An
  object's centre of mass at its body origin, its inertia pybullet's: a box, a sphere and
  a cylinder their exact solid's; a compound (a cup) or a mesh the box of its local
  bounding box (Bullet's approximation for those shapes), measured on pybullet.
- **Self-collision**: none between the robot's links (pybullet's default without
  URDF_USE_SELF_COLLISION): robot geoms contype 2 / conaffinity 1, objects and the table
  1 / 3, a held tool 4 / 1 (it touches everything but the robot).
- **Friction**: pybullet multiplies the two bodies' coefficients; MuJoCo here takes their
  geometric mean (``fricmix``), so each geom carries the square of its pybullet
  coefficient and every pair gets pybullet's product: an object's 0.6 on the table's 1.0
  slides at 0.6, two objects at 0.36, a robot link (URDF default 0.5) at 0.3. Torsional
  0.002 m and rolling 0.004 m friction on every geom (pybullet's spinning and rolling
  friction on the table's 1.0), condim 6 on objects.
- **Damping**: pybullet damps a free body's spin by 0.3 I w (1 + |w|) and its motion by
  0.04 m v (1 + |v|) (a multibody's angularDamping 0.3 and default linear damping 0.04,
  each with a quadratic term): the free joint's damping carries the linear terms, a force
  applied at every step the quadratic ones (a rolling ball's resistance is mostly them).
- **Motors**: pybullet's position control is a constraint driving each joint's velocity
  to 0.1 x its position error per step, within the force given. Here each movable joint
  has a velocity actuator (gain ``SERVO_KV``, the force range set per command) whose
  control the engine sets every step to ``POSITION_GAIN`` x the error, and a reflected
  rotor inertia (``ARMATURE``); the closed pads' slides get ``PAD_ROOM`` past their limit.
  On the servo probe (``benchmarks/bench_engine_probes.py``) the step response and the lag
  along a ramp are pybullet's within 10 %; the sag under gravity 1.6 mrad (pybullet 0.4).
- **Solver**: the seam's 240 Hz step, implicitfast integration (stable with the
  actuators' damping), elliptic friction cones (with pyramidal ones a rolling ball went
  34 % further than on pybullet, elliptic 10 %), the noslip post-solver (``NOSLIP``),
  Newton's solver at its defaults, contacts stiffer than the default (``SOLREF``).
- **No contact margins**: MuJoCo 4 adds geoms' margins and makes a contact within the
  margin act, so the arm's proximity test (``Engine.near``) asks ``mj_geomDistance``.
"""

from __future__ import annotations

import mujoco
import numpy as np

from sim import robot_model
from sim.engine import DT, scenery_boxes
from sim.objects import ObjectSpec, Part, SpecError, parts

ROBOT_TYPE, ROBOT_AFFINITY = 2, 1
OBJECT_TYPE, OBJECT_AFFINITY = 1, 3
TOOL_TYPE = 4  # a held tool: collides with objects and the table, not with the robot
SOLREF = (0.01, 1.0)  # s, damping ratio: at least twice the step, as MuJoCo requires
POSITION_GAIN = 0.1 / DT  # 1/s: pybullet's position gain 0.1 per step
SERVO_KV = {"hinge": 50.0, "slide": 200.0}  # N m s/rad, N s/m: velocity tracking gain
#: kg m^2 (kg on the slides): each joint's reflected rotor inertia. Without it the arm's
#: links are feather-light behind stiff velocity servos, and a fist meeting an object
#: kicks it ahead at 3-4x the hand's speed (probe: box-cube pushed at 0.15 m/s left at
#: 0.57 m/s, in contact 9 steps of 400); 0.05 keeps it in contact (150 steps, at most
#: 0.2-0.3 m/s, as a kinematic pusher gives) and the servo's lag pybullet's
ARMATURE = 0.05
#: m a pad may close past the URDF's limit: its target (closed) is that limit, and a
#: servo pressing a joint into MuJoCo's soft limit rattles against it (a probe: the pad
#: bounced 6 mm at 120 Hz and shook the hand); pybullet's limit is hard
PAD_ROOM = 0.002
#: the noslip post-solver's iterations: with elliptic cones a tall cylinder standing still
#: jitters at 1.5 mm/s (over the world's REST_SPEED, so it is never at rest); 5 stills it
NOSLIP = 5
SPIN, ROLL = 0.002, 0.004  # m: torsional and rolling friction
ANGULAR_DAMPING, LINEAR_DAMPING = 0.3, 0.04  # 1/s
ROBOT_FRICTION, PAD_FRICTION, TABLE_FRICTION = 0.5, 1.0, 1.0  # pybullet's coefficients


def wxyz(q) -> list[float]:
    x, y, z, w = (float(v) for v in q)
    return [w, x, y, z]


def xyzw(q) -> np.ndarray:
    w, x, y, z = (float(v) for v in q)
    return np.array([x, y, z, w])


def _friction(coefficient: float) -> list[float]:
    return [coefficient * coefficient, SPIN, ROLL]


def robot_spec() -> mujoco.MjSpec:
    """The robot alone, from the URDF: fixed base, links kept apart (no static fusing, so
    every link's frame has its name), no visual geoms."""
    robot_model.write_if_stale()
    spec = mujoco.MjSpec.from_file(str(robot_model.URDF))
    spec.compiler.fusestatic = False
    spec.compiler.discardvisual = True
    spec.option.timestep = DT
    return spec


def world_spec() -> mujoco.MjSpec:
    """The robot, its servos, the floor and the table: the world a reset makes."""
    spec = robot_spec()
    opt = spec.option
    opt.gravity = [0.0, 0.0, -9.81]
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    opt.noslip_iterations = NOSLIP
    opt.fricmix = mujoco.mjtFricMix.mjFRICMIX_GEOMETRIC
    pads = {f"{side}_{p}" for side in ("r", "l") for p in ("thumb", "fingers")}
    for geom in spec.geoms:
        geom.contype, geom.conaffinity = ROBOT_TYPE, ROBOT_AFFINITY
        link = geom.parent.name
        geom.friction = _friction(PAD_FRICTION if link in pads else ROBOT_FRICTION)
        geom.solref = SOLREF
    for joint in spec.joints:
        kind = "slide" if joint.type == mujoco.mjtJoint.mjJNT_SLIDE else "hinge"
        joint.armature = ARMATURE
        if kind == "slide":  # the closed pads' target is the URDF's limit: keep it inside
            joint.range = [joint.range[0], joint.range[1] + PAD_ROOM]
        act = spec.add_actuator(name=f"servo_{joint.name}", target=joint.name)
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.set_to_velocity(kv=SERVO_KV[kind])
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        effort = 25.0 if kind == "slide" else 200.0
        act.forcerange = [-effort, effort]
    for name, size, pos in scenery_boxes():
        _box(spec, name, size, pos)
    weld = spec.add_equality(name="hold", type=mujoco.mjtEq.mjEQ_WELD)
    weld.objtype = mujoco.mjtObj.mjOBJ_BODY
    weld.name1, weld.name2 = robot_model.tool_link("r"), "world"  # a placeholder, inactive
    weld.active = False
    weld.solref = SOLREF
    return spec


def _box(spec: mujoco.MjSpec, name: str, size, pos) -> None:
    geom = spec.worldbody.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX)
    geom.size = [s / 2 for s in size]
    geom.pos = list(pos)
    geom.contype, geom.conaffinity = OBJECT_TYPE, OBJECT_AFFINITY
    geom.friction = _friction(TABLE_FRICTION)
    geom.solref = SOLREF


def local_box(shape_parts: list[Part], spec: ObjectSpec) -> tuple[np.ndarray, np.ndarray]:
    """The object's bounding box in its own frame (lo, hi), as ``sim.engine.Engine.aabb``
    boxes each part."""
    lows, highs = [], []
    for part in shape_parts:
        half = part_half(part, spec)
        rot = np.abs(quat_matrix(part.orn))
        reach = rot @ half
        lows.append(np.asarray(part.pos) - reach)
        highs.append(np.asarray(part.pos) + reach)
    return np.min(lows, axis=0), np.max(highs, axis=0)


def quat_matrix(q) -> np.ndarray:
    """The 3 x 3 rotation of a quaternion (x, y, z, w), by MuJoCo's own routine (its last
    bits are not ``sim.geometry``'s, and the boxes must be what the physics sees)."""
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.array(wxyz(q)))
    return mat.reshape(3, 3)


def part_half(part: Part, spec: ObjectSpec) -> np.ndarray:
    """A primitive part's half extents in its own frame (a cylinder's as a box)."""
    if part.shape == "box":
        return np.array(part.dims, dtype=float)
    if part.shape == "cylinder":
        return np.array([part.dims[0], part.dims[0], part.dims[1] / 2])
    if part.shape == "sphere":
        return np.full(3, part.dims[0])
    raise ValueError(f"a {part.shape} part's box comes from its vertices")


def inertia(spec: ObjectSpec, box_half: np.ndarray) -> list[float]:
    """The diagonal inertia (kg m^2) pybullet gives the object (module docstring)."""
    m = spec.mass
    if spec.shape == "box":
        x, y, z = spec.size
        return [m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12]
    if spec.shape == "sphere":
        return [0.4 * m * spec.radius**2] * 3
    if spec.shape == "cylinder":
        r, h = spec.radius, spec.height
        side = m * (3 * r * r + h * h) / 12
        return [side, side, 0.5 * m * r * r]
    x, y, z = 2 * box_half
    return [m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12]


def add_object(spec: mujoco.MjSpec, name: str, obj: ObjectSpec, pos, orn) -> mujoco.MjsBody:
    """The object's body (a free joint, one geom per part) in ``spec``."""
    if obj.shape == "urdf":
        raise SpecError("shape", "the MuJoCo engine builds primitives, cups and meshes; "
                        "a URDF object needs the pybullet engine")  # fmt: skip
    shape_parts = parts(obj)
    body = spec.worldbody.add_body(name=name, pos=list(pos), quat=wxyz(orn))
    body.add_freejoint(name=f"{name}_free")
    for k, part in enumerate(shape_parts):
        geom = body.add_geom(name=f"{name}_{k}")
        geom.pos, geom.quat = list(part.pos), wxyz(part.orn)
        if part.shape == "box":
            geom.type, geom.size = mujoco.mjtGeom.mjGEOM_BOX, list(part.dims)
        elif part.shape == "cylinder":
            geom.type = mujoco.mjtGeom.mjGEOM_CYLINDER
            geom.size = [part.dims[0], part.dims[1] / 2, 0.0]
        elif part.shape == "sphere":
            geom.type, geom.size = mujoco.mjtGeom.mjGEOM_SPHERE, [part.dims[0], 0.0, 0.0]
        else:
            mesh = spec.add_mesh(name=f"{name}_mesh{k}", file=part.path)
            mesh.scale = [part.dims[0]] * 3
            geom.type, geom.meshname = mujoco.mjtGeom.mjGEOM_MESH, mesh.name
        geom.contype, geom.conaffinity = OBJECT_TYPE, OBJECT_AFFINITY
        geom.condim = 6
        geom.friction = _friction(obj.friction)
        geom.solref = SOLREF
        geom.mass = 0.0
    body.explicitinertial = True
    body.mass = obj.mass
    body.ipos = [0.0, 0.0, 0.0]
    body.iquat = [1.0, 0.0, 0.0, 0.0]
    half = None
    if obj.shape in ("cup", "hook", "mesh"):
        half = _compound_half(spec, shape_parts, obj)
    body.inertia = inertia(obj, half)
    return body


def _compound_half(spec, shape_parts: list[Part], obj: ObjectSpec) -> np.ndarray:
    if obj.shape in ("cup", "hook"):
        lo, hi = local_box(shape_parts, obj)
        return (hi - lo) / 2
    vertices = mesh_vertices(shape_parts[0].path, shape_parts[0].dims[0])
    return (vertices.max(axis=0) - vertices.min(axis=0)) / 2


def mesh_vertices(path: str, scale: float) -> np.ndarray:
    """The vertices (m, the mesh's own frame) of an OBJ or STL file, scaled: what its box
    and its inertia come from."""
    probe = mujoco.MjSpec()
    probe.add_mesh(name="m", file=path, scale=[scale] * 3)
    probe.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="m", mass=1.0)
    model = probe.compile()
    start, count = model.mesh_vertadr[0], model.mesh_vertnum[0]
    # the compiler centres a mesh on its volume's centre: put it back in the file's frame
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    rot = data.geom_xmat[0].reshape(3, 3)
    return model.mesh_vert[start : start + count] @ rot.T + data.geom_xpos[0]


def damping(obj_inertia: list[float], mass: float) -> list[float]:
    """The free joint's damping per dof (translation, then rotation)."""
    return [LINEAR_DAMPING * mass] * 3 + [ANGULAR_DAMPING * i for i in obj_inertia]
