"""Kinect ports -> the mirror and the noise model.

Callbacks only store the newest scene and state; the stream thread and the grab handler
apply them to the mirror and render under one lock (pybullet is not thread-safe).
"""

from __future__ import annotations

import queue
import threading
import time
from collections import OrderedDict
from concurrent.futures import Future

import numpy as np

from bus_schema import keys
from bus_schema import vision as msg
from bus_schema.arrays import encode_array
from bus_schema.codec import Codec, encode
from bus_schema.errors import BadRequest, NotReady, RequestError
from bus_schema.sim import Scene, StateMsg
from services.common import stats
from services.common.client import get_latched
from services.common.node import Node
from services.kinect.mirror import make_mirror
from services.kinect.model import KinectModel, look_at

JITTER_MAPS = 16
RENDER_CACHE = 4  # ideal renders kept by what they show (~2.5 MB each, ~3.4 with RGB)
NO_RGB = np.zeros((0, 0, 3), dtype=np.uint8)
SCENE: Codec[Scene] = Codec(Scene)
STATE: Codec[StateMsg] = Codec(StateMsg)


class Kinect:
    def __init__(self, node: Node, eye, target, rate_hz: float, renderer: str, seed: int):
        self.node = node
        self.model = KinectModel()
        self.rate_hz = rate_hz
        seeds = np.random.SeedSequence(seed).spawn(3)
        self.stream_rng, self.grab_rng = (np.random.default_rng(s) for s in seeds[:2])
        # lateral jitter maps drawn once, one picked per frame (drawing one costs ~10 ms)
        shape = (self.model.height, self.model.width)
        jitter_rng = np.random.default_rng(seeds[2])
        self.jitters = [self.model.jitter_map(jitter_rng, shape) for _ in range(JITTER_MAPS)]
        self.rendered: queue.Queue = queue.Queue(maxsize=1)
        self.lock = threading.Lock()  # guards pose and the pending grabs
        self.renderer = renderer
        self.mirror = None  # owned by the render thread (a GL context is per thread)
        self.renderer_ready = threading.Event()
        self.grabs: list[tuple[msg.Grab, Future, float]] = []
        self.pose = look_at(eye, target)
        self.eye, self.target = list(eye), list(target)
        self._scene: Scene | None = None
        self._state: bytes | None = None  # the newest state message, decoded when used
        self._synced: bytes | None = None  # the one the mirror was last brought to
        self._wake = threading.Event()  # a grab came, or a state a pending grab may need
        self._scene_version = 0  # render thread only, with the cache of the last images
        self._applied: tuple | None = None  # (objects, joints) of the state on the mirror
        self._posed: tuple = ()  # the same as a hashable key of the render cache
        self._rendered: OrderedDict[tuple, object] = OrderedDict()  # view -> its hits
        self._bodies: list | None = None  # the scene the mirror was last rebuilt from
        self.renders = 0  # images actually rendered (the rest of the frames reused them)
        self.have_scene = threading.Event()
        robot, instance = node.config.robot, node.config.instance
        self.scene_key = keys.sim_scene(robot, instance)
        node.subscriber(self.scene_key, self.on_scene)
        node.subscriber(keys.sim_state(robot, instance), self.on_state)
        self.depth_pub = node.publisher(node.key("depth"), msg.DepthFrame, congestion="drop")
        self.rgb_pub = node.publisher(node.key("rgb"), msg.RgbFrame, congestion="drop")
        node.queryable(node.key("info"), lambda: encode(self.describe()))
        node.rpc(msg.KINECT_RPC, {msg.Grab: self.handle_grab, msg.MoveCamera: self.handle_move})
        self._thread = threading.Thread(target=self._render_loop, name="kinect-render", daemon=True)
        self._publisher = threading.Thread(
            target=self._publish_loop, name="kinect-pub", daemon=True
        )
        self._thread.start()
        self._publisher.start()
        node.on_close(self._stop_threads)
        if not self.renderer_ready.wait(30.0):
            raise RuntimeError("the renderer did not start within 30 s")

    def _stop_threads(self) -> None:
        self._thread.join(3.0)  # the render loop watches node.stop
        try:
            self.rendered.put(None, timeout=1.0)
        except queue.Full:
            self.rendered.get_nowait()
            self.rendered.put(None)
        self._publisher.join(3.0)

    # --- inputs -------------------------------------------------------------------------

    def on_scene(self, sample) -> None:
        try:
            self._scene = SCENE.decode(sample.payload.to_bytes())
        except BadRequest as exc:
            self.node.log.warning("%s: ignoring a bad scene: %s", self.scene_key, exc)
            return
        self.have_scene.set()
        if self.grabs:
            self._wake.set()

    def on_state(self, sample) -> None:
        # kept as bytes: the render thread decodes only the newest (the simulator streams
        # 30 Hz of sim time during a behavior; most states are overtaken before a render)
        self._state = sample.payload.to_bytes()
        if self.grabs:
            self._wake.set()

    def _fetch_scene(self) -> None:
        """Ask the simulator's scene queryable (a late joiner's first scene)."""
        try:
            scene = get_latched(self.node.session, self.scene_key, Scene)
        except BadRequest as exc:
            self.node.log.warning("%s: ignoring a bad scene: %s", self.scene_key, exc)
            return
        if scene is not None:
            self._scene = scene
            self.have_scene.set()

    def _sync(self) -> None:
        """Apply the newest scene and state to the mirror (render thread only)."""
        raw = self._state
        state = None
        if raw is not None and raw is not self._synced:
            state = self._decode_state(raw)
            self._synced = raw
        if state is not None and any(o.id not in self.mirror.bodies for o in state.objects):
            self._fetch_scene()  # the state names a body the scene publication has not brought
        scene, self._scene = self._scene, None
        if scene is not None and scene.bodies == self._bodies:
            scene = None  # the same bodies again (a reset and the same spawn): keep them
        if scene is not None:
            self._bodies = scene.bodies
            with stats.stage("rebuild"):
                self.mirror.rebuild(scene)
            self._scene_version += 1
            self._applied, self._posed = None, ()  # new bodies: the newest state goes on them
            if state is None and raw is not None:
                state = self._decode_state(raw)
        if state is not None:
            content = (state.objects, state.joints)
            if content != self._applied:  # the idle stream repeats a still world's state
                with stats.stage("sync"):
                    self.mirror.update(state)
                self._applied = content
                self._posed = (
                    tuple((o.id, *o.pos, *o.orn) for o in state.objects),
                    tuple(sorted(state.joints.items())),
                )
            self.mirror.sim_time = state.header.sim_time

    def _decode_state(self, raw: bytes) -> StateMsg | None:
        try:
            return STATE.decode(raw)
        except BadRequest as exc:
            self.node.log.warning("ignoring a bad state message: %s", exc)
            return None

    # --- outputs ------------------------------------------------------------------------

    def info(self) -> msg.CameraInfo:
        m = self.model
        return msg.CameraInfo(fx=m.fx, fy=m.fy, cx=m.cx, cy=m.cy, width=m.width, height=m.height)

    def describe(self) -> msg.KinectInfo:
        m = self.model
        noise = msg.NoiseModel(
            axial_a=0.0012,
            axial_b=0.0019,
            axial_z0=0.4,
            lateral_px=m.lateral_px,
            baseline=m.baseline,
            subpixel=m.subpixel,
            min_range=m.min_range,
            max_range=m.max_range,
        )
        return msg.KinectInfo(
            info=self.info(),
            fov=list(m.fov_deg),
            noise=noise,
            renderer=self.mirror.renderer_name,
            rate_hz=self.rate_hz,
            renders=self.renders,
        )

    def frame(self, noise: bool = True, seed: int = -1) -> tuple[float, np.ndarray, object]:
        """(sim time, depth uint16 mm, the render's hits: ``hits.rgb()`` its colour image)
        of the mirror now (render thread only); the noise from ``seed`` when it is >= 0,
        else from the grabs' running generator."""
        with self.lock:
            pose = self.pose
        hits = self._images(pose)
        rng = np.random.default_rng(seed) if seed >= 0 else self.grab_rng
        return self.mirror.sim_time, self.reading(hits.depth, noise, rng), hits

    def reading(self, depth: np.ndarray, noise: bool, rng: np.random.Generator) -> np.ndarray:
        """Ideal depth (m) -> uint16 mm, through the Kinect model unless ``noise`` is off."""
        if noise:
            jitter = self.jitters[int(rng.integers(len(self.jitters)))]
            with stats.stage("noise"):
                return self.model.apply(depth, rng, jitter)
        m = self.model
        ok = np.isfinite(depth) & (depth >= m.min_range) & (depth <= m.max_range)
        return np.where(ok, np.round(depth * 1000), 0).astype(np.uint16)

    def _publish_loop(self) -> None:
        """Second pipeline stage: noise, encode and publish while the next frame renders."""
        while True:
            item = self.rendered.get()
            if item is None:
                return
            sim_time, hits = item
            info = self.info()
            if self.depth_pub.has_subscribers():
                depth_mm = self.reading(hits.depth, True, self.stream_rng)
                self.depth_pub.publish(sim_time=sim_time, depth=encode_array(depth_mm), info=info)
            if self.rgb_pub.has_subscribers():  # the colour image is made only when watched
                self.rgb_pub.publish(sim_time=sim_time, rgb=encode_array(hits.rgb()), info=info)

    def _render_loop(self) -> None:
        """The one thread that touches pybullet: streams frames and serves grabs."""
        self.mirror = make_mirror(self.model, self.renderer)
        self.renderer_ready.set()
        try:
            while not self.node.stop.is_set():
                try:
                    self._stream()
                except Exception:  # a scene it cannot build, say: log it, keep streaming
                    self.node.log.exception("render loop failed; starting over")
                    self._scene = None
                    self.node.stop.wait(0.5)
        finally:
            self.mirror.close()

    def _stream(self) -> None:
        period = 1.0 / self.rate_hz
        next_at = time.monotonic()
        while not self.node.stop.is_set():
            if not self.have_scene.is_set():
                self._fetch_scene()
                self._serve_grabs()
                if self.node.stop.wait(0.2):
                    return
                continue
            watched = self.depth_pub.has_subscribers() or self.rgb_pub.has_subscribers()
            if watched or self.grabs:  # else the scenes and states wait for the next grab:
                self._sync()  # a reset's scene is then often overtaken by the spawn's
            self._serve_grabs()
            if not watched:
                self._wake.wait(0.01)  # nobody watches the stream: render grabs only
                self._wake.clear()
                continue
            if time.monotonic() < next_at:
                self.node.stop.wait(min(0.005, next_at - time.monotonic()))
                continue
            with self.lock:
                pose = self.pose
            hits = self._images(pose)
            self.rendered.put((self.mirror.sim_time, hits))  # waits while one is queued
            next_at = max(next_at + period, time.monotonic())

    def _images(self, pose):
        """The ideal render of the mirror seen from ``pose`` (render thread only): its
        ``depth`` (m) and ``rgb()``. A scene that has not changed since the last render
        looks the same: the render is reused, by the stream and by grabs alike (the noise
        is drawn fresh for each frame, so a snapshot's frames differ as a real camera's
        do), and its colour image is made only once someone asks for one."""
        view = (self._scene_version, self._posed, np.asarray(pose).tobytes())
        hits = self._rendered.get(view)
        if hits is None:
            with stats.stage("render"):
                hits = self.mirror.cast(pose)
            self.renders += 1
            self._rendered[view] = hits
            while len(self._rendered) > RENDER_CACHE:
                self._rendered.popitem(last=False)
        self._rendered.move_to_end(view)
        return hits

    def _serve_grabs(self) -> None:
        """Answer each pending grab whose sim time the mirror has reached, or whose time is up."""
        with self.lock:
            pending, self.grabs = self.grabs, []
        keep = []
        for req, future, deadline in pending:
            if not self.have_scene.is_set():
                if time.monotonic() > deadline:
                    future.set_exception(NotReady("no scene from the simulator yet"))
                else:
                    keep.append((req, future, deadline))
            elif self.mirror.sim_time >= req.min_sim_time:
                sim_time, depth, hits = self.frame(req.noise, req.seed)
                if req.rgb:
                    with stats.stage("shade"):
                        rgb = hits.rgb()
                with stats.stage("encode"):
                    reply = msg.GrabReply(
                        sim_time=sim_time,
                        depth=encode_array(depth),
                        rgb=encode_array(rgb if req.rgb else NO_RGB),
                        info=self.info(),
                    )
                future.set_result(reply)
            elif time.monotonic() > deadline:
                future.set_exception(
                    RequestError(
                        f"the simulator's state reached sim time {self.mirror.sim_time:.3f} s, "
                        f"not {req.min_sim_time} s, within {req.wait} s",
                        field="min_sim_time",
                        code="timeout",
                    )
                )
            else:
                keep.append((req, future, deadline))
        with self.lock:
            self.grabs.extend(keep)

    # --- handlers -----------------------------------------------------------------------

    def handle_grab(self, req: msg.Grab) -> msg.GrabReply:
        future: Future = Future()
        with self.lock:
            self.grabs.append((req, future, time.monotonic() + req.wait))
        self._wake.set()
        return future.result(timeout=req.wait + 10.0)

    def handle_move(self, req: msg.MoveCamera) -> msg.MoveCameraReply:
        for name, value in (("eye", req.eye), ("target", req.target)):
            if len(value) != 3:
                raise BadRequest(f"`{name}` must be 3 numbers (m), got {value}", name)
        if np.linalg.norm(np.subtract(req.target, req.eye)) < 0.05:
            raise BadRequest("`target` must be at least 5 cm from `eye`", "target")
        pose = look_at(req.eye, req.target)
        with self.lock:
            self.pose = pose
            self.eye, self.target = list(req.eye), list(req.target)
        return msg.MoveCameraReply(eye=self.eye, target=self.target)
