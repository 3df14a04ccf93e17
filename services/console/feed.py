"""A ``Feed``: per worker that a page looks at, the Kinect's RGB stream (and its depth while
a page shows depth) and perception's objects stream followed, the newest JPEG and the newest
boxes projected into the image (``overlay.py``) kept; nothing is followed while no page
looks (perception and the Kinect then do no work for the console)."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import zenoh

from bus_schema import keys
from bus_schema.arrays import decode_array
from bus_schema.codec import Codec
from bus_schema.perception import PerceivedObjects
from bus_schema.vision import CameraInfo, DepthFrame, RgbFrame
from services.common import stats
from services.common.transform import fetch_transform, transform_of
from services.console import images
from services.console.overlay import Labeller, overlay

if TYPE_CHECKING:
    from services.console.service import Console

RGB: Codec[RgbFrame] = Codec(RgbFrame)
DEPTH: Codec[DepthFrame] = Codec(DepthFrame)
OBJECTS: Codec[PerceivedObjects] = Codec(PerceivedObjects)


class Feed:
    """One worker's images and boxes, followed while ``users`` > 0."""

    def __init__(self, console: Console, worker: str | None):
        self.console, self.worker = console, worker
        robot = console.node.config.robot
        self.keys = {
            "rgb": keys.kinect_rgb(robot, worker),
            "depth": keys.kinect_depth(robot, worker),
            "objects": keys.perception_objects(robot, worker),
            "transform": keys.calibration_transform(robot, worker),
        }
        self.users = 0
        self.depth_users = 0
        self.lock = threading.Lock()  # the boxes and the labels (Zenoh's threads take it)
        self.follow_lock = threading.Lock()  # the subscriptions (never held by a callback)
        self.raw: dict[str, bytes | None] = {"rgb": None, "depth": None}
        self.jpeg: dict[str, tuple[int, float, bytes] | None] = {"rgb": None, "depth": None}
        self.boxes: tuple[int, list[dict]] = (0, [])
        self.intrinsics: CameraInfo | None = None
        self.transform: np.ndarray | None = None
        self.labeller = Labeller()
        self._subs: dict[str, zenoh.Subscriber] = {}
        self._wake = threading.Event()
        self._encoder: threading.Thread | None = None
        self._boxes_seq = 0

    # --- following -----------------------------------------------------------------------

    def _subscribe(self, name: str, callback: Callable[[zenoh.Sample], None]) -> None:
        if name not in self._subs:
            guarded = self.console.node.guarded(self.keys[name], callback)
            self._subs[name] = self.console.node.session.declare_subscriber(
                self.keys[name], guarded
            )

    def _unsubscribe(self, name: str) -> None:
        sub = self._subs.pop(name, None)
        if sub is not None:
            sub.undeclare()

    def join(self, depth: bool) -> None:
        with self.follow_lock:
            self.users += 1
            self.depth_users += int(depth)
            self._follow()

    def leave(self, depth: bool) -> None:
        with self.follow_lock:
            self.users = max(0, self.users - 1)
            self.depth_users = max(0, self.depth_users - int(depth))
            self._follow()

    def _follow(self) -> None:
        """Subscribe to what the feed's users look at, undeclare the rest (under
        ``follow_lock``; an undeclare may wait for a running callback, which takes
        ``lock`` only)."""
        if self.users > 0:
            self._subscribe("rgb", lambda s: self._on_frame("rgb", s))
            self._subscribe("objects", self._on_objects)
            self._subscribe("transform", self._on_transform)
            if self.transform is None:
                threading.Thread(target=self._fetch_transform, daemon=True).start()
            if self._encoder is None:  # one per feed, idle while nothing comes
                self._encoder = threading.Thread(
                    target=self._encode_loop, name=f"console encoder {self.worker}", daemon=True
                )
                self._encoder.start()
        else:
            for name in ("rgb", "objects", "transform"):
                self._unsubscribe(name)
        if self.depth_users > 0 and self.users > 0:
            self._subscribe("depth", lambda s: self._on_frame("depth", s))
        else:
            self._unsubscribe("depth")

    def close(self) -> None:
        with self.follow_lock:
            self.users = self.depth_users = 0
            self._follow()
        self._wake.set()
        if self._encoder is not None:
            self._encoder.join(1.0)

    # --- inputs (Zenoh's threads) ----------------------------------------------------------

    def _on_frame(self, kind: str, sample: zenoh.Sample) -> None:
        self.raw[kind] = sample.payload.to_bytes()  # the newest; decoded by the encoder
        self._wake.set()

    def _on_transform(self, sample: zenoh.Sample) -> None:
        matrix = transform_of(
            sample.payload.to_bytes(), self.keys["transform"], self.console.node.log
        )
        if matrix is not None:
            self.transform = matrix

    def _fetch_transform(self) -> None:
        matrix = fetch_transform(
            self.console.node.session, self.keys["transform"], self.console.node.log
        )
        if matrix is not None:
            self.transform = matrix

    def _on_objects(self, sample: zenoh.Sample) -> None:
        message = OBJECTS.decode(sample.payload.to_bytes())
        seen = [(o.id, o.box) for o in message.objects if o.presence > 0]
        hidden = {o.id for o in message.objects if o.presence == 0 and o.last_box}
        seen += [(o.id, o.last_box) for o in message.objects if o.id in hidden]
        self.set_boxes(seen, hidden)

    def set_boxes(
        self, seen: list[tuple[int, list[float]]] | None = None, hidden: set[int] | None = None
    ) -> None:
        """Project ``seen`` (track, box) with the labels as they are now (None: the last
        boxes again, relabelled: the language's names changed). ``hidden``: the tracks
        not seen now, drawn where they were last seen and marked ``hidden`` when the
        language had named them (an unnamed one may be a speck seen once)."""
        with self.lock:
            if seen is None:
                seen = [(b["track"], b["_box"]) for b in self.boxes[1]]
                hidden = {b["track"] for b in self.boxes[1] if b.get("hidden")}
            labels = self.labeller.assign(seen)
            drawn = overlay(seen, labels, self.transform, self.intrinsics)
            for item, (track, box) in zip(drawn, seen, strict=True):
                item["_box"] = list(box)
                item["hidden"] = track in (hidden or ())
            drawn = [item for item in drawn if not item["hidden"] or item["number"] >= 0]
            self._boxes_seq += 1
            self.boxes = (self._boxes_seq, drawn)
        self.console.changed()

    # --- encoding (its own thread) ---------------------------------------------------------

    def _encode_loop(self) -> None:
        last = 0.0
        while not self.console.node.stop.is_set():
            if not self._wake.wait(0.5):
                continue
            wait = last + 1.0 / self.console.fps - time.monotonic()
            if wait > 0:  # the page's rate cap: the newest frame after the wait is sent
                time.sleep(wait)
            self._wake.clear()
            last = time.monotonic()
            for kind in ("rgb", "depth"):
                raw, self.raw[kind] = self.raw[kind], None
                if raw is None:
                    continue
                try:
                    self._encode(kind, raw)
                except Exception:  # a bad frame is logged and skipped; the feed goes on
                    self.console.node.log.exception("%s: frame not shown", self.keys[kind])
            self.console.changed()

    def _encode(self, kind: str, raw: bytes) -> None:
        with stats.stage(f"encode:{kind}"):
            if kind == "rgb":
                frame = RGB.decode(raw)
                image = decode_array(frame.rgb, "rgb", dtype="uint8")
            else:
                frame = DEPTH.decode(raw)
                image = images.depth_colour(decode_array(frame.depth, "depth", dtype="uint16"))
            self.intrinsics = frame.info
            self.jpeg[kind] = (frame.header.seq, frame.header.sim_time, images.jpeg(image))
