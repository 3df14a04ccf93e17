"""A render-only copy of the simulator's scene in this process's own pybullet client.

Built from the scene description (``icub/sim/scene``) and kept current from the state
stream (object poses, joint angles): no memory is shared with the simulator. Rendering uses
pybullet's EGL plugin on Mesa when it loads, else TinyRenderer. The plugin must be loaded
before any body is created, or it renders a blank image.
"""

from __future__ import annotations

import logging
import pkgutil

import numpy as np
import pybullet as pb

from services.kinect.model import KinectModel, view_matrix

log = logging.getLogger("afford.kinect")

NEAR, FAR = 0.1, 6.0
_GEOM = {
    "box": pb.GEOM_BOX,
    "cylinder": pb.GEOM_CYLINDER,
    "sphere": pb.GEOM_SPHERE,
    "mesh": pb.GEOM_MESH,
}


class Mirror:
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

    def rebuild(self, scene: dict) -> None:
        """Replace everything with the bodies of a scene description (a decoded map).

        The whole client is reset: removing bodies one by one leaves pybullet's visual
        shapes behind, and a Kinect mirroring thousands of interactions grew by ~0.25 MB
        and rendered ~3 % slower every 10 rebuilds."""
        pb.resetSimulation(physicsClientId=self.client)
        self.robot = -1
        self.bodies.clear()
        scenery = 0
        for spec in scene["bodies"]:
            pose = spec["pose"]
            if spec["kind"] == "robot":
                self.robot = pb.loadURDF(
                    spec["path"],
                    pose["pos"],
                    pose["orn"],
                    useFixedBase=True,
                    physicsClientId=self.client,
                )
                self.robot_joints = {
                    pb.getJointInfo(self.robot, j, physicsClientId=self.client)[1].decode(): j
                    for j in range(pb.getNumJoints(self.robot, physicsClientId=self.client))
                }
                continue
            body = self._visual_body(spec)
            if spec["kind"] == "object":
                self.bodies[spec["id"]] = body
            else:
                scenery -= 1
                self.bodies[scenery] = body  # negative keys: never moved by the state stream

    def _visual_body(self, spec: dict) -> int:
        pose = spec["pose"]
        if not spec["parts"] and spec["path"]:
            return pb.loadURDF(
                spec["path"],
                pose["pos"],
                pose["orn"],
                globalScaling=spec["scale"],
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
        meshes = any(p["shape"] == "mesh" for p in spec["parts"])
        if meshes:
            args["fileNames"], args["meshScales"] = [], []
        for part in spec["parts"]:
            shape, dims = part["shape"], part["dims"]
            args["shapeTypes"].append(_GEOM[shape])
            args["radii"].append(dims[0] if shape in ("cylinder", "sphere") else 0.0)
            args["halfExtents"].append(list(dims) if shape == "box" else [0.0, 0.0, 0.0])
            args["lengths"].append(dims[1] if shape == "cylinder" else 0.0)
            args["visualFramePositions"].append(part["pos"])
            args["visualFrameOrientations"].append(part["orn"])
            if meshes:
                args["fileNames"].append(part["path"])
                args["meshScales"].append([dims[0]] * 3 if shape == "mesh" else [1.0] * 3)
        color = spec["color"] or [0.7, 0.7, 0.7, 1.0]
        vis = pb.createVisualShapeArray(
            rgbaColors=[color] * len(spec["parts"]), physicsClientId=self.client, **args
        )
        return pb.createMultiBody(0, -1, vis, pose["pos"], pose["orn"], physicsClientId=self.client)

    def update(self, state: dict) -> None:
        """Apply a state message (decoded map): object poses and joint angles."""
        for obj in state["objects"]:
            body = self.bodies.get(obj["id"])
            if body is not None:
                pb.resetBasePositionAndOrientation(
                    body, obj["pos"], obj["orn"], physicsClientId=self.client
                )
        if self.robot >= 0:
            for name, angle in state["joints"].items():
                joint = self.robot_joints.get(name)
                if joint is not None:
                    pb.resetJointState(self.robot, joint, angle, physicsClientId=self.client)
        self.sim_time = state["header"]["sim_time"]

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
