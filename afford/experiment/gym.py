"""A gymnasium environment: one step is one behavior on one object.

``reset`` puts one catalogue object on the table at one of the experiment's reachable
placements (chosen with the episode's seed, or named in ``options``: ``{"object":
"box-cube", "placement": 3}``) and returns what perception sees of it: the 133-slot
feature vector (``core.features.LAYOUT``). Each ``step(action)`` carries out the behavior
``BEHAVIORS[action]`` on it, lets the world settle and returns the new perceived features.
``info`` carries the tutor's effect label (``label``), the object's pose series during the
behavior (``samples``: rows of t, x, y, z, qx, qy, qz, qw), whether the hand reached and
touched it, and, as ground truth for analysis only, the object's name and placement; no
ground truth is in the observation. The episode ends (``terminated``) when the object is
grasped, knocked over or gone, or perception no longer sees it; it is truncated after
``max_steps`` behaviors. The reward is 1 when the effect is ``target_effect`` (when one is
given), else 0: the environment is for learning what behaviors do, a task's reward is the
user's to wrap around it.

Two backends: ``"inprocess"`` runs the bare simulator, the Kinect model and perception's
pipeline in this process (fast, no services; the camera pose is the Kinect's configured
one, no calibration step; one renderer per thread, shared by that thread's environments),
and ``"bus"`` drives the running stack (``router`` or ``client``: its simulator,
perception and calibration). Both are seeded: the same seed
gives the same episode (the bus backend asks perception for seeded snapshots).

gymnasium is an optional extra: ``pip install 'afford[gym]'``.
"""

from __future__ import annotations

import threading
from typing import Any

import gymnasium as gym
import numpy as np

from afford import ENV_ID
from bus_schema.sim import BEHAVIORS, PlacementEntry
from core.features import LAYOUT
from core.matching import nearest

ENDS = frozenset({"grasped", "knocked", "disappeared"})  # the object is no longer on the table
_RENDER = threading.local()  # the in-process backend's renderer, one per thread (EGL)


class InProcess:
    """The bare simulator, the Kinect's model and perception's pipeline, in this process."""

    def __init__(self, frames: int = 1):
        from services.kinect.mirror import Mirror
        from services.kinect.model import EYE, TARGET, KinectModel, look_at
        from services.perception.pipeline import PipelineSettings, detect
        from services.simulator.scene import scene_message, state_message
        from sim.interaction import perform
        from sim.objects import load_catalogue
        from sim.placements import placements
        from sim.world import World

        self.detect, self.perform = detect, perform
        self.scene_message, self.state_message = scene_message, state_message
        self.catalogue = load_catalogue()
        self.entries = [
            PlacementEntry(name=p.name, index=p.index, x=p.x, y=p.y, yaw=p.yaw, reachable=True)
            for p in placements(self.catalogue)
            if p.reachable
        ]
        self.world = World(seed=0)
        self.model = KinectModel()
        if getattr(_RENDER, "mirror", None) is None:  # one renderer per thread, kept until
            # the process ends: closing a second EGL context leaves the first rendering stale
            _RENDER.mirror, _RENDER.scene_of = Mirror(self.model), None
        self.mirror = _RENDER.mirror
        self.camera = look_at(EYE, TARGET)
        m = self.model
        self.intrinsics = m  # the model is its own pinhole
        self.settings = PipelineSettings()
        self.frames = frames
        self.oid = 0
        self.rng = np.random.default_rng(0)
        self.near = (0.0, 0.0)

    def place(self, entry: PlacementEntry, seed: int) -> np.ndarray | None:
        self.world.reset(seed=seed)
        self.rng = np.random.default_rng(seed)
        spec = self.catalogue[entry.name]
        self.oid = self.world.spawn(spec, entry.x, entry.y, entry.yaw)
        self.world.settle(2.0)
        self.near = (entry.x, entry.y)
        _RENDER.scene_of = None  # new bodies: the renderer rebuilds before the next frame
        return self.observe()

    def observe(self) -> np.ndarray | None:
        """The perceived features of the object (nearest the last place it was seen),
        averaged over the frames; None when no frame shows it."""
        world = self.world
        if _RENDER.scene_of is not self:  # the bodies of this world (shared renderer)
            self.mirror.rebuild(self.scene_message(world, "gym"))
            _RENDER.scene_of = self
        self.mirror.update(self.state_message(world, "gym"))  # the poses and joints now
        sums, boxes, seen = np.zeros(len(LAYOUT)), np.zeros(7), 0
        for _ in range(self.frames):
            _, depth = self.mirror.render(self.camera)
            reading = self.model.apply(depth, self.rng)
            found, _ = self.detect(reading, self.intrinsics, self.camera, self.settings)
            best = nearest(found, self.near, within=None)
            if best is None:
                continue
            sums += best.features
            boxes += best.box
            seen += 1
        if not seen:
            return None
        features = sums / seen
        features[-1] = seen / self.frames  # presence, as a snapshot reports it
        self.near = tuple(boxes[:2] / seen)
        return features

    def act(self, behavior: str) -> tuple[np.ndarray | None, dict]:
        outcome = self.perform(self.world, self.oid, behavior)
        self.world.settle(2.0)
        result = outcome.result
        info = {
            "label": outcome.label,
            "samples": np.array(result.samples, dtype=np.float64).reshape(-1, 8),
            "reached": result.reached,
            "touched": result.touched,
        }
        return (None if outcome.label in ENDS else self.observe()), info

    def close(self) -> None:
        self.world.close()  # the renderer stays: the next environment of this thread reuses it
        if _RENDER.scene_of is self:
            _RENDER.scene_of = None


class Bus:
    """The running stack's simulator, perception and calibration (one worker), driven as
    the collector drives them (``afford.experiment.collector.Worker``)."""

    def __init__(self, client, instance: str | None = None, frames: int = 1):

        from afford.experiment.collector import Worker

        self.worker = Worker(client, instance, frames)
        self.sim = self.worker.bus.sim
        self.entries = [p for p in self.sim.placements(timeout=900).placements if p.reachable]
        self.worker.calibrate()  # perception sees nothing without it
        self.sim_id, self.track, self.seed = 0, None, 0

    def place(self, entry: PlacementEntry, seed: int) -> np.ndarray | None:
        spawned, t0 = self.worker.place(entry.name, entry.x, entry.y, entry.yaw, seed)
        self.sim_id, self.seed = spawned.id, seed
        seen = self.worker.perceive(t0, (entry.x, entry.y), None, self._next_seed())
        self.track = None if seen is None else seen.id
        return None if seen is None else np.array(seen.features)

    def _next_seed(self) -> int:
        self.seed += 1_000  # each snapshot of the episode its own noise, the same every run
        return self.seed

    def act(self, behavior: str) -> tuple[np.ndarray | None, dict]:
        from bus_schema.arrays import decode_array

        reply = self.sim.act(behavior=behavior, object=self.sim_id, timeout=120)
        t1 = self.sim.settle(max_time=2.0).sim_time
        info = {
            "label": reply.effect,
            "samples": decode_array(reply.samples, "samples", dtype="float64", shape=(None, 8)),
            "reached": reply.reached,
            "touched": reply.touched,
        }
        if reply.effect in ENDS or self.track is None:
            return None, info
        found = self.worker.perceive(t1, (0.0, 0.0), self.track, self._next_seed())
        if found is None or found.presence <= 0:
            return None, info
        return np.array(found.features), info

    def close(self) -> None:
        return None


class AffordanceEnv(gym.Env):
    """See the module's doc. ``backend``: "inprocess" or "bus" (with ``router`` or
    ``client``); ``objects``: only these catalogue objects; ``frames``: Kinect frames
    averaged per observation."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        backend: str = "inprocess",
        *,
        router: str = "",
        client: Any = None,
        instance: str | None = None,
        objects: list[str] | None = None,
        frames: int = 1,
        max_steps: int = 5,
        target_effect: str | None = None,
    ):
        if backend not in ("inprocess", "bus"):
            raise ValueError(f"backend must be 'inprocess' or 'bus', not {backend!r}")
        if max_steps < 1 or frames < 1:
            raise ValueError("max_steps and frames must be >= 1")
        self._owned = None
        if backend == "bus":
            from services.common.client import Client

            if client is None:
                if not router:
                    raise ValueError("the bus backend needs `router` (tcp/HOST:PORT) or `client`")
                client = self._owned = Client(router)
            self.backend: InProcess | Bus = Bus(client, instance, frames)
        else:
            self.backend = InProcess(frames)
        entries = self.backend.entries
        if objects is not None:
            unknown = sorted(set(objects) - {e.name for e in entries})
            if unknown:
                raise ValueError(f"no reachable placements for {unknown}")
            entries = [e for e in entries if e.name in objects]
        self.entries = entries
        self.max_steps = max_steps
        self.target_effect = target_effect
        self.action_space = gym.spaces.Discrete(len(BEHAVIORS))
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (len(LAYOUT),), np.float64)
        self.steps = 0
        self.entry: PlacementEntry | None = None
        self.last = np.zeros(len(LAYOUT))
        self.closed = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if self.closed:
            raise RuntimeError("the environment is closed: make a new one")
        super().reset(seed=seed)
        options = options or {}
        chosen = self.entries
        if "object" in options:
            chosen = [e for e in chosen if e.name == options["object"]]
            if "placement" in options:
                chosen = [e for e in chosen if e.index == options["placement"]]
            if not chosen:
                raise ValueError(f"no reachable placement matches {options}")
        self.entry = chosen[int(self.np_random.integers(len(chosen)))]
        episode_seed = int(self.np_random.integers(2**31 - 1))
        features = self.backend.place(self.entry, episode_seed)
        self.steps = 0
        unseen = features is None
        self.last = np.zeros(len(LAYOUT)) if unseen else np.asarray(features, dtype=np.float64)
        return self.last.copy(), {**self._truth(), "unseen": unseen}

    def step(self, action):
        if self.closed:
            raise RuntimeError("the environment is closed: make a new one")
        if not self.entry:
            raise RuntimeError("call reset() before step()")
        if not self.action_space.contains(action):
            raise ValueError(f"action must be 0..{len(BEHAVIORS) - 1}, not {action!r}")
        behavior = BEHAVIORS[int(action)]
        features, info = self.backend.act(behavior)
        self.steps += 1
        gone = features is None
        if not gone:
            self.last = np.asarray(features, dtype=np.float64)
        reward = float(self.target_effect is not None and info["label"] == self.target_effect)
        terminated = gone or info["label"] in ENDS
        truncated = not terminated and self.steps >= self.max_steps
        info = {**info, **self._truth(), "behavior": behavior, "unseen": gone}
        return self.last.copy(), reward, terminated, truncated, info

    def _truth(self) -> dict:
        return {"object": self.entry.name, "placement": self.entry.index}

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        self.backend.close()
        if self._owned is not None:
            self._owned.close()
            self._owned = None


gym.register(id=ENV_ID, entry_point="afford.experiment.gym:AffordanceEnv")
