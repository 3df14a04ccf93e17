"""A render-only copy of the simulator's scene, kept in this process: no memory is shared
with the simulator.

Built from the scene description (``icub/sim/scene``) and kept current from the state
stream (object poses, joint angles). ``Mirror`` (the default) renders by casting the
camera's rays on the CPU (``services.kinect.raycast``): the robot's links (and a URDF
object's) are posed by the URDF's own forward kinematics (``core.urdf``), every other body
from its parts; no physics engine and no GL context in the process. ``GLMirror`` renders
with pybullet's renderers (EGL on Mesa, or TinyRenderer); ``make_mirror`` picks one by name
(``AFFORD_RENDERER``).
"""

from __future__ import annotations

import logging
import pkgutil

import numpy as np
import pybullet as pb  # GLMirror's: a client of it holds ~30 MB, so Mirror makes none

from bus_schema.sim import (
    BoxPart,
    CylinderPart,
    MeshPart,
    Scene,
    SceneBody,
    ScenePart,
    SpherePart,
    StateMsg,
)
from core.urdf import Urdf, pose_matrix
from services.kinect.model import KinectModel, view_matrix
from services.kinect.raycast import Hits, Raycaster, Shape, load_obj

log = logging.getLogger("afford.kinect")

NEAR, FAR = 0.1, 6.0
RENDERERS = ("raycast", "egl", "tiny")
_GEOM = {
    "box": pb.GEOM_BOX,
    "cylinder": pb.GEOM_CYLINDER,
    "sphere": pb.GEOM_SPHERE,
    "mesh": pb.GEOM_MESH,
}


def make_mirror(model: KinectModel, renderer: str = "raycast"):
    """The mirror for ``renderer``: raycast (CPU, the default), egl or tiny (pybullet's)."""
    if renderer not in RENDERERS:
        raise ValueError(f"renderer must be one of {RENDERERS}, got {renderer!r}")
    if renderer == "raycast":
        return Mirror(model)
    return GLMirror(model, use_egl=renderer == "egl")


def part_shape(part: ScenePart, color, meshes: dict) -> Shape:
    """A scene part as a ray-cast Shape."""
    rgb = tuple(color[:3])
    if isinstance(part, BoxPart):
        return Shape("box", tuple(part.half), rgb)
    if isinstance(part, SpherePart):
        return Shape("sphere", (part.radius,), rgb)
    if isinstance(part, CylinderPart):
        return Shape("cylinder", (part.radius, part.length / 2), rgb)
    return Shape("mesh", (), rgb, _mesh(meshes, part.path, part.scale))


def _mesh(meshes: dict, path: str, scale: float) -> np.ndarray:
    key = (path, float(scale))
    if key not in meshes:
        meshes[key] = load_obj(path, scale)
    return meshes[key]


def visual_shapes(urdf: Urdf, meshes: dict) -> list[tuple[str, Shape, np.ndarray]]:
    """(link, shape, the shape's pose in the link's frame) of each of a URDF's visuals; a
    capsule is a cylinder with a sphere on each end."""
    out = []
    for v in urdf.visuals:
        rgb = tuple(v.rgba[:3])
        if v.kind == "box":
            out.append((v.link, Shape("box", tuple(d / 2 for d in v.dims), rgb), v.origin))
        elif v.kind == "sphere":
            out.append((v.link, Shape("sphere", v.dims, rgb), v.origin))
        elif v.kind in ("cylinder", "capsule"):
            radius, length = v.dims
            out.append((v.link, Shape("cylinder", (radius, length / 2), rgb), v.origin))
            if v.kind == "capsule":
                for end in (-length / 2, length / 2):
                    cap = v.origin @ pose_matrix((0.0, 0.0, end), (0.0, 0.0, 0.0, 1.0))
                    out.append((v.link, Shape("sphere", (radius,), rgb), cap))
        else:  # a mesh, scaled alike on every axis (the catalogue's and pybullet's are)
            out.append((v.link, Shape("mesh", (), rgb, _mesh(meshes, v.path, v.dims[0])), v.origin))
    return out


class Mirror:
    """The scene as posed shapes, rendered by ray casting (``services.kinect.raycast``)."""

    renderer_name = "raycast"

    def __init__(self, model: KinectModel):
        self.model = model
        self.caster = Raycaster(model)
        self.bodies: dict[int, np.ndarray] = {}  # body key -> its 4x4 pose (as the state has it)
        self.parts: dict[int, list[tuple[Shape, np.ndarray]]] = {}  # key -> shapes, local poses
        self.linked: dict[int, tuple[Urdf, list]] = {}  # key -> its URDF and link shapes
        self.urdfs: dict[tuple[str, float], tuple[Urdf, list]] = {}  # parsed once per file
        self.meshes: dict = {}
        self.joints: dict[str, float] = {}  # the robot's angles
        self.sim_time = -1.0
        self._scenery: tuple = ()  # what the still scenery is (its bodies' names and poses)
        self._behind: tuple[tuple, Hits] | None = None  # (scenery and camera, its hits)
        log.info("renderer: %s", self.renderer_name)

    def rebuild(self, scene: Scene) -> None:
        """Replace every body by those of a scene description."""
        self.bodies.clear()
        self.parts.clear()
        self.linked.clear()
        scenery = 0
        self._scenery = tuple(
            (spec.name, tuple(spec.pose.pos), tuple(spec.pose.orn))
            for spec in scene.bodies
            if spec.kind == "scenery"
        )
        for spec in scene.bodies:
            if spec.kind == "object":
                key = spec.id
            else:
                scenery -= 1
                key = scenery  # negative keys: never moved by the state stream
            self.bodies[key] = pose_matrix(spec.pose.pos, spec.pose.orn)
            if spec.kind == "robot" or (not spec.parts and spec.path):
                self.linked[key] = self._urdf(spec.path, spec.scale or 1.0)
            else:
                color = spec.color or [0.7, 0.7, 0.7, 1.0]
                self.parts[key] = [
                    (part_shape(p, color, self.meshes), pose_matrix(p.pos, p.orn))
                    for p in spec.parts
                ]

    def _urdf(self, path: str, scale: float) -> tuple[Urdf, list]:
        key = (path, float(scale))
        if key not in self.urdfs:
            urdf = Urdf(path, scale)
            self.urdfs[key] = (urdf, visual_shapes(urdf, self.meshes))
        return self.urdfs[key]

    def update(self, state: StateMsg) -> None:
        """Apply a state message: object poses and joint angles."""
        for obj in state.objects:
            if obj.id in self.bodies:
                self.bodies[obj.id] = pose_matrix(obj.pos, obj.orn)
        self.joints = dict(state.joints)
        self.sim_time = state.header.sim_time

    def shapes(self, still: bool | None = None) -> list[tuple[Shape, np.ndarray]]:
        """Every shape of the scene with its pose (robot frame) now; ``still``: only the
        scenery's (True), or all but those (False)."""
        out = []
        for key, parts in self.parts.items():
            if still is not None and (key < 0) != still:
                continue
            pose = self.bodies[key]
            out += [(shape, pose @ local) for shape, local in parts]
        if still:
            return out
        for key, (urdf, shapes) in self.linked.items():
            # the state's pose of a body is its centre of mass's (pybullet's)
            links = urdf.link_poses(self.joints, self.bodies[key] @ urdf.base_from_com)
            out += [(shape, links[link] @ local) for link, shape, local in shapes]
        return out

    def cast(self, pose: np.ndarray) -> Hits:
        """What a camera whose optical frame has ``pose`` sees (its depth: m along the
        optical axis, inf where nothing is within the far plane; its RGB when asked)."""
        view = (self._scenery, np.asarray(pose).tobytes(), id(self.caster))
        if self._behind is None or self._behind[0] != view:  # the still scenery, cast once
            self._behind = (view, self.caster.cast(pose, self.shapes(still=True), NEAR))
        hits = self.caster.cast(pose, self.shapes(still=False), NEAR, behind=self._behind[1])
        hits.depth[hits.depth > FAR] = np.inf
        return hits

    def render(self, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """RGB (HxWx3 uint8) and ideal depth along the optical axis (HxW float, m; inf where
        nothing is within the far plane) from a camera whose optical frame has ``pose``."""
        hits = self.cast(pose)
        return hits.rgb(), hits.depth.astype(np.float64)

    def close(self) -> None:
        """Nothing to release (no client, no context)."""


class Rendered:
    """A GL render in the ray caster's shape: ``depth`` and ``rgb()``."""

    def __init__(self, depth: np.ndarray, rgb: np.ndarray):
        self.depth, self._rgb = depth, rgb

    def rgb(self) -> np.ndarray:
        return self._rgb


class GLMirror:
    """The mirror rendered by pybullet (``getCameraImage``): its EGL plugin on Mesa when
    ``use_egl`` and it loads, else TinyRenderer. Kept to check the ray caster against
    (``benchmarks/bench_kinect.py``); each EGL context holds ~0.3 GiB of Mesa's llvmpipe."""

    def __init__(self, model: KinectModel, use_egl: bool = True):
        self.model = model
        self.client = pb.connect(pb.DIRECT)
        self.renderer_name = "tinyrenderer"
        self.renderer = pb.ER_TINY_RENDERER
        if use_egl:
            egl = pkgutil.get_loader("eglRenderer")
            if egl is not None:
                plugin = pb.loadPlugin(
                    egl.get_filename(), "_eglRendererPlugin", physicsClientId=self.client
                )
                if plugin >= 0:
                    self.renderer_name = "egl"
                    self.renderer = pb.ER_BULLET_HARDWARE_OPENGL
        log.info("renderer: %s", self.renderer_name)
        self.bodies: dict[int, int] = {}  # object id -> body
        self.robot = -1
        self.robot_joints: dict[str, int] = {}
        self.sim_time = -1.0
        self.projection = model.projection(NEAR, FAR)

    def rebuild(self, scene: Scene) -> None:
        """Replace everything with the bodies of a scene description.

        The whole client is reset: removing bodies one by one leaves pybullet's visual
        shapes behind, and a Kinect mirroring thousands of interactions grew by ~0.25 MB
        and rendered ~3 % slower every 10 rebuilds."""
        pb.resetSimulation(physicsClientId=self.client)
        self.robot = -1
        self.bodies.clear()
        scenery = 0
        for spec in scene.bodies:
            pose = spec.pose
            if spec.kind == "robot":
                self.robot = pb.loadURDF(
                    spec.path,
                    pose.pos,
                    pose.orn,
                    useFixedBase=True,
                    physicsClientId=self.client,
                )
                self.robot_joints = {
                    pb.getJointInfo(self.robot, j, physicsClientId=self.client)[1].decode(): j
                    for j in range(pb.getNumJoints(self.robot, physicsClientId=self.client))
                }
                continue
            body = self._visual_body(spec)
            if spec.kind == "object":
                self.bodies[spec.id] = body
            else:
                scenery -= 1
                self.bodies[scenery] = body  # negative keys: never moved by the state stream

    def _visual_body(self, spec: SceneBody) -> int:
        pose = spec.pose
        if not spec.parts and spec.path:
            return pb.loadURDF(
                spec.path,
                pose.pos,
                pose.orn,
                globalScaling=spec.scale,
                physicsClientId=self.client,
            )
        args: dict[str, list] = {
            k: []
            for k in (
                "shapeTypes",
                "radii",
                "halfExtents",
                "lengths",
                "visualFramePositions",
                "visualFrameOrientations",
            )
        }
        meshes = any(isinstance(p, MeshPart) for p in spec.parts)
        if meshes:
            args["fileNames"], args["meshScales"] = [], []
        for part in spec.parts:
            args["shapeTypes"].append(_GEOM[part.__struct_config__.tag])
            args["radii"].append(getattr(part, "radius", 0.0))
            args["halfExtents"].append(getattr(part, "half", [0.0, 0.0, 0.0]))
            args["lengths"].append(getattr(part, "length", 0.0))
            args["visualFramePositions"].append(part.pos)
            args["visualFrameOrientations"].append(part.orn)
            if meshes:
                args["fileNames"].append(getattr(part, "path", ""))
                args["meshScales"].append([getattr(part, "scale", 1.0)] * 3)
        color = spec.color or [0.7, 0.7, 0.7, 1.0]
        vis = pb.createVisualShapeArray(
            rgbaColors=[color] * len(spec.parts), physicsClientId=self.client, **args
        )
        return pb.createMultiBody(0, -1, vis, pose.pos, pose.orn, physicsClientId=self.client)

    def update(self, state: StateMsg) -> None:
        """Apply a state message: object poses and joint angles."""
        for obj in state.objects:
            body = self.bodies.get(obj.id)
            if body is not None:
                pb.resetBasePositionAndOrientation(
                    body, obj.pos, obj.orn, physicsClientId=self.client
                )
        if self.robot >= 0:
            for name, angle in state.joints.items():
                joint = self.robot_joints.get(name)
                if joint is not None:
                    pb.resetJointState(self.robot, joint, angle, physicsClientId=self.client)
        self.sim_time = state.header.sim_time

    def cast(self, pose: np.ndarray) -> Rendered:
        """The render from ``pose`` as the ray caster's ``Hits`` are used: ``depth``, ``rgb()``."""
        rgb, depth = self.render(pose)
        return Rendered(depth, rgb)

    def render(self, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """RGB (HxWx3 uint8) and ideal depth along the optical axis (HxW float, m; inf where
        nothing is within the far plane) from a camera whose optical frame has ``pose``."""
        m = self.model
        _, _, rgba, zbuf, _ = pb.getCameraImage(
            m.width,
            m.height,
            view_matrix(pose),
            self.projection,
            renderer=self.renderer,
            flags=pb.ER_NO_SEGMENTATION_MASK,
            physicsClientId=self.client,
        )
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(m.height, m.width, 4)[:, :, :3]
        zbuf = np.asarray(zbuf, dtype=np.float64).reshape(m.height, m.width)
        depth = FAR * NEAR / (FAR - (FAR - NEAR) * zbuf)
        depth[zbuf >= 1.0] = np.inf
        return rgb, depth

    def close(self) -> None:
        if pb.isConnected(self.client):
            pb.disconnect(self.client)
