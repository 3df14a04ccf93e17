"""Simulator ports -> sim/ calls: the RPC handlers, the scene description, the state stream.

One world per process. pybullet is not thread-safe, so every handler takes the world lock;
the state stream publishes from inside a behavior (30 Hz of sim time), at the end of every
op that changes the world (so a snapshot asked for that sim time need not wait for the
next idle tick) and from an idle thread (30 Hz of wall time) when no request holds it.
"""

from __future__ import annotations

import threading
import time

import msgspec
import numpy as np

from bus_schema import sim as msg
from bus_schema.arrays import encode_array
from bus_schema.codec import encode
from bus_schema.errors import BadRequest, NotFound, RequestError
from services.common import stats
from services.common.node import Node
from services.simulator.scene import object_poses, scene_bodies
from sim import uniform
from sim.arm import FINGERS_DOWN, Arm
from sim.interaction import perform, perform_with
from sim.objects import EXTRAS, ObjectSpec, SpecError, adjectives, load_catalogue
from sim.placements import placements
from sim.safety import reach_problem
from sim.tool import NotATool, is_hook, is_tool
from sim.world import DT, TABLE_X, TABLE_Y, UnknownObject, World


def engine_version(world: World) -> str:
    """The version of the world's engine package (the provenance a run records)."""
    from importlib import metadata

    try:
        return metadata.version(world.engine.name)
    except metadata.PackageNotFoundError:
        return "unknown"


def _timed(step):
    """``World.step`` that counts its wall time as the stage ``physics`` (one per call)."""

    def timed(n: int = 1) -> None:
        started = time.perf_counter()
        step(n)
        stats.add_stage("physics", time.perf_counter() - started)

    return timed


class Simulator:
    def __init__(
        self, node: Node, seed: int, gui: bool, state_hz: float, engine: str | None = None
    ):
        self.node = node
        self.lock = threading.Lock()
        self.resets = 0  # reset ops served: a new table each (the objects reply says so)
        self.world = World(seed=seed, gui=gui, engine=engine)
        node.log.info("physics engine: %s %s", self.world.engine.name, engine_version(self.world))
        self.world.step = _timed(self.world.step)  # the profile's `physics` stage
        self.catalogue = load_catalogue()  # the thesis's 35: the placements' objects
        self.extras = load_catalogue(EXTRAS)  # served beside them (the hooks)
        node.on_close(self.world.close)
        self.state_pub = node.publisher(node.key("state"), msg.StateMsg, congestion="drop")
        node.queryable(node.key("scene"), self.scene_bytes)
        self.scene_pub = node.publisher(node.key("scene"), msg.Scene, congestion="block")
        node.rpc(
            msg.SIM_RPC,
            {
                msg.Reset: self.handle_reset,
                msg.Spawn: self.handle_spawn,
                msg.Remove: self.handle_remove,
                msg.Place: self.handle_place,
                msg.Objects: self.handle_objects,
                msg.State: self.handle_state,
                msg.Act: self.handle_act,
                msg.ToolAct: self.handle_tool_act,
                msg.Settle: self.handle_settle,
                msg.Reach: self.handle_reach,
                msg.Catalogue: self.handle_catalogue,
                msg.Placements: self.handle_placements,
                msg.EngineInfo: self.handle_info,
            },
            errors={UnknownObject: "not_found", SpecError: "bad_request"},
        )
        self._still: tuple[float, dict] | None = None  # the last state published
        self._idle = threading.Thread(target=self._idle_loop, args=(state_hz,), daemon=True)
        self._idle.start()
        node.on_close(lambda: self._idle.join(2.0))

    # --- helpers ------------------------------------------------------------------------

    def info(self, oid: int) -> msg.ObjectInfo:
        body = self.world.get(oid)
        pos, orn = self.world.pose(oid)
        return msg.ObjectInfo(
            id=oid,
            name=body.spec.name,
            noun=body.spec.noun,
            shape=body.spec.shape,
            adjectives=adjectives(body.spec) if body.spec.extents[2] > 0 else {},
            pose=msg.Pose(pos=pos.tolist(), orn=orn.tolist()),
            on_table=self.world.on_table(oid),
        )

    def _object(self, oid: int, field: str = "object") -> int:
        if oid not in self.world.bodies:
            raise NotFound(f"no object {oid}; objects: {sorted(self.world.bodies)}", field=field)
        return oid

    def publish_state(self) -> None:
        with stats.stage("state"):
            self._publish_state()

    def _publish_state(self) -> None:
        fields = {"objects": object_poses(self.world), "joints": self.world.joint_angles()}
        self.state_pub.publish(sim_time=self.world.time, **fields)
        self._still = (self.world.time, fields)

    def _idle_loop(self, hz: float) -> None:
        """The stream between ops: the state the last op ended with, again (every op that
        changes the world publishes when it ends, so between ops the world is that one:
        no pybullet call)."""
        while not self.node.stop.wait(1.0 / hz):
            if self.lock.locked():
                continue  # an op is running: it streams the states itself
            still = self._still
            try:
                if still is not None:
                    self.state_pub.publish(sim_time=still[0], **still[1])
                elif self.lock.acquire(blocking=False):  # nothing published yet
                    try:
                        self.publish_state()
                    finally:
                        self.lock.release()
            except Exception:
                self.node.log.exception("state stream failed")

    def scene_bytes(self) -> bytes:
        with self.lock:
            return encode(self.scene())

    def scene(self) -> msg.Scene:
        return msg.Scene(
            header=self.scene_pub.header(self.world.time), bodies=scene_bodies(self.world)
        )

    def scene_changed(self) -> None:
        """Publish the scene after bodies came or went (caller holds the lock)."""
        self.scene_pub.publish_message(self.scene())

    # --- handlers -----------------------------------------------------------------------

    def handle_reset(self, req: msg.Reset) -> msg.ResetReply:
        with self.lock:
            self.world.reset(req.seed)
            self.resets += 1
            self.scene_changed()
            self.publish_state()
            return msg.ResetReply(seed=req.seed, sim_time=self.world.time)

    def handle_spawn(self, req: msg.Spawn) -> msg.SpawnReply:
        spec = self._spec(req)
        self._on_table(req.x, req.y)
        with self.lock:
            oid = self.world.spawn(spec, req.x, req.y, req.yaw)
            self.scene_changed()
            self.publish_state()
            return msg.SpawnReply(object=self.info(oid))

    def handle_place(self, req: msg.Place) -> msg.SpawnReply:
        self._on_table(req.x, req.y)
        with self.lock:
            self.world.place(self._object(req.object), req.x, req.y, req.yaw)
            self.publish_state()
            return msg.SpawnReply(object=self.info(req.object))

    def _on_table(self, x: float, y: float) -> None:
        if not TABLE_X[0] <= x <= TABLE_X[1]:
            raise BadRequest(f"`x` must be on the table, in {list(TABLE_X)} m, got {x}", "x")
        if not TABLE_Y[0] <= y <= TABLE_Y[1]:
            raise BadRequest(f"`y` must be on the table, in {list(TABLE_Y)} m, got {y}", "y")

    def _spec(self, req: msg.Spawn) -> ObjectSpec:
        if bool(req.name) == (req.body is not None):
            raise BadRequest("give either `name` (a catalogue object) or `body`", "name")
        if req.name:
            spec = self.catalogue.get(req.name) or self.extras.get(req.name)
            if spec is None:
                raise NotFound(
                    f"no catalogue object {req.name!r}; the `catalogue` op lists them",
                    field="name",
                )
            return spec
        shape = req.body.__struct_config__.tag
        fields = msgspec.structs.asdict(req.body)  # the spec's keywords, each checked
        if hasattr(req.body, "size"):
            fields["size"] = tuple(req.body.size)
        try:
            return ObjectSpec(name=f"custom-{shape}", shape=shape, **fields)
        except SpecError as exc:  # what the contract cannot know: a path that is not there
            raise BadRequest(str(exc), field=f"body.{exc.field}") from None

    def handle_remove(self, req: msg.Remove) -> msg.ObjectsReply:
        with self.lock:
            self.world.remove(self._object(req.object))
            self.scene_changed()
            self.publish_state()
            return self._objects()

    def handle_objects(self, _: msg.Objects) -> msg.ObjectsReply:
        with self.lock:
            return self._objects()

    def _objects(self) -> msg.ObjectsReply:
        return msg.ObjectsReply(
            objects=[self.info(oid) for oid in self.world.bodies],
            sim_time=self.world.time,
            resets=self.resets,
        )

    def handle_state(self, _: msg.State) -> msg.StateReply:
        with self.lock:
            return msg.StateReply(
                sim_time=self.world.time,
                objects=[self.info(oid) for oid in self.world.bodies],
                joints=self.world.joint_angles(),
            )

    def handle_act(self, req: msg.Act) -> msg.ActReply:
        with self.lock:
            oid = self._object(req.object)
            outcome = perform(self.world, oid, req.behavior, req.hand or None, self.publish_state)
            self.publish_state()
        return self._act_reply(req.behavior, oid, outcome)

    def handle_tool_act(self, req: msg.ToolAct) -> msg.ActReply:
        with self.lock:
            oid = self._object(req.object)
            tool = self._object(req.tool, "tool")
            if tool == oid:
                raise BadRequest("`tool` must be another object than `object`", "tool")
            try:
                outcome = perform_with(self.world, oid, tool, req.behavior, self.publish_state)
            except NotATool as exc:
                raise BadRequest(str(exc), "tool") from None
            self.publish_state()
        return self._act_reply(req.behavior, oid, outcome)

    def _act_reply(self, behavior: str, oid: int, outcome) -> msg.ActReply:
        result, (p0, o0), (p1, o1) = outcome.result, outcome.before, outcome.after
        samples = np.array(result.samples, dtype=np.float64).reshape(-1, 8)
        return msg.ActReply(
            behavior=behavior,
            object=oid,
            hand=result.hand,
            effect=outcome.label,
            reached=result.reached,
            touched=result.touched,
            closed_on_object=result.closed_on_object,
            reason=result.reason,
            duration=result.duration,
            before=msg.Pose(pos=p0.tolist(), orn=o0.tolist()),
            after=msg.Pose(pos=p1.tolist(), orn=o1.tolist()),
            touches=[
                msg.TouchEvent(time=t.time, link=t.link, force=t.force) for t in result.touches
            ],
            samples=encode_array(samples),
            engine=self.world.engine.name,
        )

    def handle_info(self, _: msg.EngineInfo) -> msg.EngineInfoReply:
        return msg.EngineInfoReply(
            engine=self.world.engine.name,
            version=engine_version(self.world),
            dt=DT,
            seed=self.world.seed,
        )

    def handle_settle(self, req: msg.Settle) -> msg.SettleReply:
        with self.lock:
            took = self.world.settle(req.max_time)
            self.publish_state()
            return msg.SettleReply(took=took, sim_time=self.world.time)

    def handle_reach(self, req: msg.Reach) -> msg.ReachReply:
        with self.lock:
            arm = Arm(self.world, req.hand, self.publish_state)
            target = (req.x, req.y, req.z)
            problem = reach_problem(self.world, req.hand, target, arm.tool_pose()[0])
            if problem is not None:
                code, why = problem
                raise RequestError(why, code=code)
            if req.check:
                return msg.ReachReply(
                    reached=True, error=0.0, tool=list(target), sim_time=self.world.time
                )
            arm.ready()
            error, _ = arm.move((req.x, req.y, req.z), FINGERS_DOWN, speed=0.5)
            arm.hold(0.2)
            tool, _ = arm.tool_pose()
            self.publish_state()
            return msg.ReachReply(
                reached=error < 0.01, error=error, tool=tool.tolist(), sim_time=self.world.time
            )

    def handle_catalogue(self, req: msg.Catalogue) -> msg.CatalogueReply:
        served = [*self.catalogue.values(), *(self.extras.values() if req.extras else ())]
        return msg.CatalogueReply(
            objects=[
                msg.CatalogueEntry(
                    name=s.name,
                    noun=s.noun,
                    shape=s.shape,
                    extents=list(s.extents),
                    mass=s.mass,
                    adjectives=adjectives(s),
                    tool=is_tool(s),
                    hook=is_hook(s),
                    extra=s.name in self.extras,
                )
                for s in served
            ]
        )

    def handle_placements(self, req: msg.Placements) -> msg.PlacementsReply:
        return msg.PlacementsReply(
            placements=[
                msg.PlacementEntry(
                    name=p.name, index=p.index, x=p.x, y=p.y, yaw=p.yaw, reachable=p.reachable
                )
                for p in (uniform.placements if req.uniform else placements)(
                    self.catalogue, req.seed, req.total
                )
            ]
        )
