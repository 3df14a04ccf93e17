"""Calibration ports -> marker detection, kinematics and the fit.

``calibrate`` refuses (``conflict``, before anything moves) while any object is in the
world; on a clear table it drives the simulator's hands through a set of poses (``reach``), grabs a
Kinect frame of each settled pose, finds the markers, puts them in the robot frame with
the robot's kinematics, and fits the camera-to-robot transform. The result is served on a
queryable (late joiners get it), published when it changes, and saved to the data folder
(loaded again at start).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from bus_schema import calibration as msg
from bus_schema import keys
from bus_schema.arrays import decode_array
from bus_schema.codec import encode
from bus_schema.errors import BadRequest, RequestError, Unreachable
from bus_schema.vision import KinectInfo
from services.calibration.markers import MarkerKinematics, detect, robust_fit
from services.common.client import Client, get_latched, relay
from services.common.node import Node
from sim.robot_model import MARKER_RADIUS, MARKERS, URDF

#: (hand, x, y, z): hand 0 right, 1 left; points over the near table, both sides.
_RIGHT = [[-0.22, 0.18, 0.12], [-0.30, 0.10, 0.05], [-0.26, 0.24, 0.02], [-0.34, 0.16, 0.10]]
DEFAULT_POSES = [[0, *p] for p in _RIGHT] + [[1, x, -y, z] for x, y, z in _RIGHT]


class Calibration:
    def __init__(self, node: Node):
        self.node = node
        robot, instance = node.config.robot, node.config.instance
        bus = Client(node.session, robot, instance, errors=relay)
        self.sim, self.kinect = bus.sim, bus.kinect
        self.kinect_info = keys.kinect_info(robot, instance)
        self.kinematics = MarkerKinematics(str(URDF), list(MARKERS))
        node.on_close(self.kinematics.close)
        self.path = Path(node.config.data_dir) / "calibration" / f"{node.config.instance_name}.json"
        self.current = self._load()
        self.pub = node.publisher(node.key("transform"), msg.Transform, congestion="block")
        node.queryable(node.key("transform"), lambda: encode(self._message()))
        node.rpc(msg.CALIBRATION_RPC, {msg.Calibrate: self.handle_calibrate})

    def _load(self) -> dict:
        try:
            return json.loads(self.path.read_text())
        except (FileNotFoundError, json.JSONDecodeError):
            return {
                "camera_to_robot": np.eye(4).ravel().tolist(),
                "rms": 0.0,
                "markers": 0,
                "calibrated_at": 0.0,
                "valid": False,
            }

    def _message(self) -> msg.Transform:
        return msg.Transform(header=self.pub.header(), **self.current)

    def handle_calibrate(self, req: msg.Calibrate) -> msg.CalibrateReply:
        poses = req.poses or DEFAULT_POSES
        for i, pose in enumerate(poses):
            if len(pose) != 4 or pose[0] not in (0, 1):
                raise BadRequest(
                    f"`poses[{i}]` must be [hand 0|1, x, y, z], got {pose}", f"poses[{i}]"
                )
        self._refuse_unless_clear()
        intrinsics = self._kinect_info().info
        camera, robot, seen = [], [], {m: 0 for m in MARKERS}
        for hand, x, y, z in poses:
            self.sim.reach(hand="rl"[int(hand)], x=x, y=y, z=z)
            state = self.sim.state()
            frame = self.kinect.grab(min_sim_time=state.sim_time)
            colors = {name: rgb for name, (_, _, rgb) in MARKERS.items()}
            found = detect(
                decode_array(frame.rgb, "rgb", dtype="uint8"),
                decode_array(frame.depth, "depth", dtype="uint16"),
                colors,
                intrinsics,
                MARKER_RADIUS,
            )
            truth = self.kinematics.markers(state.joints)
            for name, point in found.items():
                camera.append(point)
                robot.append(truth[name])
                seen[name] += 1
        if len(camera) < 3:
            raise Unreachable(f"only {len(camera)} marker sightings; the fit needs 3")
        transform, rms, rejected = robust_fit(np.array(camera), np.array(robot))
        if rms > req.max_rms:
            raise Unreachable(
                f"the fit's rms residual is {1000 * rms:.0f} mm (> {1000 * req.max_rms:.0f} mm): "
                "something hides or mimics the markers; clear the table and park the arms "
                "(the simulator's `reset`), then calibrate again. The previous calibration "
                "is kept.",
            )
        self.current = {
            "camera_to_robot": transform.ravel().tolist(),
            "rms": rms,
            "markers": len(camera) - rejected,
            "calibrated_at": time.time(),
            "valid": True,
        }
        self.path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_suffix(".tmp")
        tmp.write_text(json.dumps(self.current, indent=1))
        tmp.replace(self.path)
        self.pub.publish_message(self._message())
        self.node.log.info("calibrated: rms %.4f m over %d markers", rms, len(camera) - rejected)
        return msg.CalibrateReply(
            camera_to_robot=self.current["camera_to_robot"],
            rms=rms,
            markers=len(camera) - rejected,
            rejected=rejected,
            seen=seen,
        )

    def _refuse_unless_clear(self) -> None:
        """Refuse (``conflict``, nothing moved) while any object is in the world: the
        poses swing both hands low over the near table, and an object there is thrown,
        nudged or hides a marker (measured: a ball thrown 24 cm, a box and a cup nudged
        5 mm, and the fit refused only after); one held in a hand is swung with it."""
        objects = self.sim.objects(timeout=10).objects  # a quick op: 10 s is no service
        if not objects:
            return
        listed = ", ".join(
            f"object {o.id} ({o.name}) at ({o.pose.pos[0]:.2f}, {o.pose.pos[1]:.2f})"
            + ("" if o.on_table else ", off the table")
            for o in objects[:5]
        )
        more = f" and {len(objects) - 5} more" if len(objects) > 5 else ""
        raise RequestError(
            f"calibrating swings both arms low over the near table: it must be clear first, "
            f"and {listed}{more} would be in the way. Take them off (the simulator's "
            "`remove`) or `reset` it (which also parks the arms), then calibrate. Nothing "
            "was moved; the previous calibration is kept.",
            code="conflict",
        )

    def _kinect_info(self) -> KinectInfo:
        """What the Kinect serves on its info queryable (its intrinsics)."""
        key = self.kinect_info
        try:
            value = get_latched(self.node.session, key, KinectInfo, timeout=10.0)
        except BadRequest as exc:
            raise RequestError(f"{key} serves no KinectInfo: {exc}", code="unavailable") from None
        if value is None:
            raise RequestError(f"nothing is served on {key}; is the Kinect up?", code="unavailable")
        return value
