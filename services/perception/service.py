"""Perception ports -> the pipeline and the tracker.

The depth callback only keeps the newest frame (and counts the ones it replaced); one
worker thread processes the newest frame, so perception never queues behind a fast stream.
Snapshots grab frames of a known sim time from the Kinect and run them through the same
tracker, so their ids are the stream's ids.
"""

from __future__ import annotations

import threading

import numpy as np

from bus_schema import keys
from bus_schema import perception as msg
from bus_schema.codec import Codec, encode
from bus_schema.errors import NotReady, RequestError
from bus_schema.vision import DepthFrame
from core.features import LAYOUT, absent
from services.common import stats
from services.common.client import Client, relay
from services.common.node import Node
from services.common.transform import Pinhole, fetch_transform, transform_of
from services.perception.frames import depth_array
from services.perception.pipeline import Detection, PipelineSettings, detect
from services.perception.tracker import Tracker

DEPTH_FRAME: Codec[DepthFrame] = Codec(DepthFrame)


class Perception:
    def __init__(self, node: Node, settings: PipelineSettings, lazy: bool = True):
        self.node = node
        self.settings = settings
        self.lazy = lazy  # follow the depth stream only while the objects stream has listeners
        self.tracker = Tracker()
        self.lock = threading.Lock()  # the tracker and the transform
        robot, instance = node.config.robot, node.config.instance
        self.kinect = Client(node.session, robot, instance, errors=relay).kinect
        self.transform_key = keys.calibration_transform(robot, instance)
        self.transform: np.ndarray | None = None
        self._frame: dict | None = None
        self._skipped = 0
        self._wake = threading.Event()
        self.pub = node.publisher(node.key("objects"), msg.PerceivedObjects, congestion="drop")
        layout = msg.Layout(header=self.pub.header(), names=LAYOUT)
        node.queryable(node.key("layout"), lambda: encode(layout))
        node.subscriber(self.transform_key, self.on_transform)
        self.depth_key = keys.kinect_depth(robot, instance)
        self._depth_sub = None  # declared while someone listens to the objects (lazy)
        if not lazy:
            self._depth_sub = node.subscriber(self.depth_key, self.on_depth)
        node.rpc(
            msg.PERCEPTION_RPC,
            {msg.Snapshot: self.handle_snapshot, msg.ResetTracks: self.handle_reset},
        )
        self._worker = threading.Thread(target=self._loop, daemon=True)
        self._worker.start()
        node.on_close(self._stop)

    # --- inputs -------------------------------------------------------------------------

    def on_transform(self, sample) -> None:
        self._set_transform(
            transform_of(sample.payload.to_bytes(), self.transform_key, self.node.log)
        )

    def _set_transform(self, matrix: np.ndarray | None) -> None:
        if matrix is not None:
            with self.lock:
                self.transform = matrix

    def _fetch_transform(self) -> None:
        self._set_transform(fetch_transform(self.node.session, self.transform_key, self.node.log))

    def on_depth(self, sample) -> None:
        if self._frame is not None:
            self._skipped += 1
        self._frame = sample.payload.to_bytes()  # decoded (and checked) by the worker thread
        self._wake.set()

    # --- processing ---------------------------------------------------------------------

    def process(self, depth: np.ndarray, intrinsics: Pinhole) -> tuple[list[Detection], dict]:
        if self.transform is None:
            self._fetch_transform()
        with self.lock:
            transform = self.transform
        if transform is None:
            raise NotReady("no valid calibration yet: calibrate the Kinect first")
        return detect(depth, intrinsics, transform, self.settings)

    def _track(self, detections: list[Detection]) -> list[msg.PerceivedObject]:
        with self.lock:
            assigned, missing = self.tracker.update([d.box for d in detections])
            tracks = {t.id: (t.box.tolist(), t.missing) for t in self.tracker.tracks}
        out = [
            msg.PerceivedObject(
                id=assigned[i], box=d.box.tolist(), features=d.features.tolist(), presence=1.0
            )
            for i, d in enumerate(detections)
        ]
        out += [
            msg.PerceivedObject(
                id=t, box=[0.0] * 7, features=absent().tolist(), presence=0.0,
                last_box=tracks[t][0], unseen_for=tracks[t][1],
            )
            for t in missing
        ]  # fmt: skip
        return sorted(out, key=lambda o: o.id)

    def _follow_listeners(self) -> None:
        """Lazy mode: subscribe to the Kinect's depth stream only while the objects stream
        has subscribers, so an unwatched Kinect stops rendering its stream too (it renders
        on demand for the snapshots, which never depend on the stream)."""
        wanted = self.pub.has_subscribers()
        if wanted and self._depth_sub is None:
            callback = self.node.guarded(self.depth_key, self.on_depth)
            self._depth_sub = self.node.session.declare_subscriber(self.depth_key, callback)
        elif not wanted and self._depth_sub is not None:
            self._depth_sub.undeclare()
            self._depth_sub = None
            self._frame = None

    def _loop(self) -> None:
        while not self.node.stop.is_set():
            if self.lazy:
                self._follow_listeners()
            if not self._wake.wait(0.2):
                continue
            self._wake.clear()
            frame, self._frame = self._frame, None
            skipped, self._skipped = self._skipped, 0
            if frame is None:
                continue
            try:
                decoded = DEPTH_FRAME.decode(frame)  # the contract's type: names a bad field
                depth = depth_array(decoded)
                detections, _ = self.process(depth, decoded.info)
            except RequestError as exc:
                self.node.log.debug("frame skipped: %s", exc)
                continue
            self.pub.publish(
                sim_time=decoded.header.sim_time,
                frame_seq=decoded.header.seq,
                skipped=skipped,
                objects=self._track(detections),
            )

    def _stop(self) -> None:
        self._wake.set()
        self._worker.join(3.0)
        if self.lazy and self._depth_sub is not None:
            self._depth_sub.undeclare()
            self._depth_sub = None

    # --- handlers -----------------------------------------------------------------------

    def handle_snapshot(self, req: msg.Snapshot) -> msg.SnapshotReply:
        sums: dict[int, np.ndarray] = {}
        boxes: dict[int, np.ndarray] = {}
        seen: dict[int, int] = {}
        last: dict[int, msg.PerceivedObject] = {}  # each object as the last frame saw it
        sim_time = -1.0
        for k in range(req.frames):
            seed = req.seed + k if req.seed >= 0 else -1
            with stats.stage("grab"):
                frame = self.kinect.grab(min_sim_time=req.min_sim_time, seed=seed, rgb=False)
            sim_time = frame.sim_time
            depth = depth_array(frame)
            with stats.stage("detect"):
                detections, times = self.process(depth, frame.info)
            for name, ms in times.items():  # the pipeline's own stages, for the profile
                stats.add_stage(f"detect:{name}", ms / 1e3)
            for obj in self._track(detections):
                seen.setdefault(obj.id, 0)
                last[obj.id] = obj
                if obj.presence > 0:
                    seen[obj.id] += 1
                    sums[obj.id] = sums.get(obj.id, 0) + np.array(obj.features)
                    boxes[obj.id] = boxes.get(obj.id, 0) + np.array(obj.box)
        objects = []
        for oid, count in sorted(seen.items()):
            if count:
                features, box = sums[oid] / count, boxes[oid] / count
                presence = count / req.frames
                features[-1] = presence
            else:
                features, box, presence = absent(), np.zeros(7), 0.0
            hidden = last[oid] if count == 0 else None
            objects.append(
                msg.PerceivedObject(
                    id=oid, box=box.tolist(), features=features.tolist(), presence=presence,
                    last_box=hidden.last_box if hidden else [],
                    unseen_for=hidden.unseen_for if hidden else 0,
                )
            )  # fmt: skip
        return msg.SnapshotReply(sim_time=sim_time, frames=req.frames, objects=objects)

    def handle_reset(self, _: msg.ResetTracks) -> msg.ResetTracksReply:
        with self.lock:
            forgotten = len(self.tracker.tracks)
            self.tracker.reset()
        return msg.ResetTracksReply(forgotten=forgotten)
