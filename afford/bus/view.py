"""``afford view``: a 3-D recording of what the robot sees, for the Rerun viewer.

Follows the Kinect's depth stream (the point cloud in the robot's frame, through the
calibration's transform, coloured by height), perception's objects (boxes with their ids and
sizes, rotated by their yaw) and the simulator's state (the hands, placed by the robot's
kinematics from the joint angles, as calibration does). Everything is logged on the
timelines ``frame`` (the Kinect's frame number) and ``sim_time`` into an .rrd file that
``rerun FILE.rrd`` opens (the viewer comes with the rerun-sdk package).
"""

from __future__ import annotations

import logging
import threading
import time
from pathlib import Path

import numpy as np
import rerun as rr
import zenoh

from bus_schema import keys
from bus_schema.codec import Codec
from bus_schema.errors import BadRequest
from bus_schema.header import Header
from bus_schema.perception import PerceivedObjects
from bus_schema.sim import StateMsg
from bus_schema.vision import DepthFrame
from services.calibration.markers import MarkerKinematics
from services.common.transform import fetch_transform
from services.perception.frames import depth_array
from services.perception.pipeline import PipelineSettings, cloud
from sim.robot_model import write_if_stale

LOG = logging.getLogger("afford.view")
HANDS = ("led_r_hand", "led_l_hand")
CODECS = {"depth": Codec(DepthFrame), "objects": Codec(PerceivedObjects), "state": Codec(StateMsg)}


def heights_to_colors(z: np.ndarray, lo: float = -0.06, hi: float = 0.25) -> np.ndarray:
    """Table-level points dark blue, higher ones toward yellow (uint8 RGB)."""
    t = np.clip((z - lo) / (hi - lo), 0.0, 1.0)[:, None]
    low, high = np.array([30, 60, 160]), np.array([250, 220, 40])
    return (low + t * (high - low)).astype(np.uint8)


class Viewer:
    """Logs bus traffic to a Rerun recording; each callback only queues, one thread logs."""

    def __init__(self, session: zenoh.Session, robot: str, output: Path, stride: int = 3):
        self.session, self.robot, self.output, self.stride = session, robot, output, stride
        self.frames = 0
        self.counts = {"cloud": 0, "objects": 0, "hands": 0}
        self._transform: np.ndarray | None = None
        self._latest: dict[str, object] = {}
        self._wake = threading.Event()
        self._lock = threading.Lock()
        self.kinematics = MarkerKinematics(str(write_if_stale()), list(HANDS))
        self.recording = rr.RecordingStream("afford", recording_id=f"afford-{time.time_ns()}")
        self.recording.save(str(output))
        self.recording.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)

    def transform(self) -> np.ndarray | None:
        if self._transform is None:
            key = keys.calibration_transform(self.robot)
            self._transform = fetch_transform(self.session, key, LOG)
        return self._transform

    def on_sample(self, kind: str):
        codec = CODECS[kind]

        def queue(sample: zenoh.Sample) -> None:
            try:
                message = codec.decode(sample.payload.to_bytes())
            except BadRequest as exc:
                LOG.warning("skipping a bad %s message: %s", kind, exc)
                return
            with self._lock:  # only the newest of each kind: the viewer never falls behind
                self._latest[kind] = message
            self._wake.set()

        return queue

    def wait(self, timeout: float) -> bool:
        """True once something arrived (within ``timeout`` s)."""
        arrived = self._wake.wait(timeout)
        self._wake.clear()
        return arrived

    def log_pending(self) -> None:
        with self._lock:
            latest, self._latest = self._latest, {}
        depth = latest.get("depth")
        if depth is not None:
            self._log_cloud(depth)
        if "objects" in latest:
            self._log_objects(latest["objects"])
        if "state" in latest:
            self._log_hands(latest["state"])

    def _at(self, header: Header) -> None:
        self.recording.set_time("sim_time", duration=max(0.0, header.sim_time))

    def _log_cloud(self, frame: DepthFrame) -> None:
        transform = self.transform()
        if transform is None:
            return  # no calibration yet: no robot frame to draw in
        self.recording.set_time("frame", sequence=frame.header.seq)
        self._at(frame.header)
        try:
            depth = depth_array(frame)
        except BadRequest as exc:
            LOG.warning("skipping a depth frame: %s", exc)
            return
        points = cloud(depth, frame.info, transform, self.stride)
        s = PipelineSettings()
        keep = (points[:, 0] >= s.x[0] - 0.1) & (points[:, 0] <= s.x[1])
        keep &= (np.abs(points[:, 1]) <= s.y[1]) & (points[:, 2] >= s.z[0])
        points = points[keep]
        colors = heights_to_colors(points[:, 2])
        self.recording.log("world/cloud", rr.Points3D(points, colors=colors, radii=0.002))
        self.frames += 1
        self.counts["cloud"] += 1

    def _log_objects(self, message: PerceivedObjects) -> None:
        self.recording.set_time("frame", sequence=message.frame_seq)
        self._at(message.header)
        seen = [o for o in message.objects if o.presence > 0]
        boxes = np.array([o.box for o in seen]).reshape(-1, 7)
        labels = [
            f"id {o.id}: {100 * b[4]:.0f}x{100 * b[5]:.0f}x{100 * b[6]:.0f} cm"
            for o, b in zip(seen, boxes, strict=True)
        ]
        self.recording.log(
            "world/objects",
            rr.Boxes3D(
                centers=boxes[:, :3],
                half_sizes=boxes[:, 4:7] / 2,
                rotation_axis_angles=[
                    rr.RotationAxisAngle(axis=(0, 0, 1), radians=b[3]) for b in boxes
                ],
                labels=labels,
            ),
        )
        self.counts["objects"] += 1

    def _log_hands(self, state: StateMsg) -> None:
        self._at(state.header)
        hands = self.kinematics.markers(state.joints)
        positions = np.array([hands[name] for name in HANDS])
        self.recording.log(
            "world/hands",
            rr.Points3D(positions, radii=0.015, labels=["right hand", "left hand"]),
        )
        self.counts["hands"] += 1

    def close(self) -> None:
        self.recording.flush()
        self.recording.disconnect()
        self.kinematics.close()


def cmd_view(session: zenoh.Session, robot: str, output: Path, duration: float, frames: int) -> int:
    """Record the 3-D view until ``duration`` s passed or ``frames`` clouds were logged
    (0: no limit; Ctrl-C stops), then print how to open it."""
    viewer = Viewer(session, robot, output)
    subs = [
        session.declare_subscriber(keys.kinect_depth(robot), viewer.on_sample("depth")),
        session.declare_subscriber(keys.perception_objects(robot), viewer.on_sample("objects")),
        session.declare_subscriber(keys.sim_state(robot), viewer.on_sample("state")),
    ]
    started = time.monotonic()
    try:
        while True:
            if duration and time.monotonic() - started >= duration:
                break
            if frames and viewer.frames >= frames:
                break
            if viewer.wait(0.2):
                viewer.log_pending()
    except KeyboardInterrupt:
        pass  # Ctrl-C ends the recording; what was logged is written below
    finally:
        for sub in subs:
            sub.undeclare()
        viewer.close()
    if viewer.transform() is None:
        print("no calibration yet: no point cloud (calibrate the Kinect first)")
    counts = ", ".join(f"{n} {kind}" for kind, n in viewer.counts.items())
    print(f"wrote {output} ({counts}); open it with: rerun {output}")
    return 0
