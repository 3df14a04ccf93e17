"""Planner ports -> services.planner.plan over the other services' models, through the bus.

Everything the planner knows comes from other services at request time: the effect
prototypes (and, for d_e, their members) from the concept service, behavior effect
probabilities from the affordance service, the object's features from a perception
snapshot, the object's pose and the table from the simulator. Execution is
``services.planner.execute`` (bus-free) over ``_BusWorld``: each step through the simulator
(act, settle), perceived, categorised by the concept service, re-planned on a surprise.
"""

from __future__ import annotations

import itertools
import threading
import time

import numpy as np

from bus_schema import keys
from bus_schema import planner as msg
from bus_schema.errors import BadRequest, NotFound
from bus_schema.sim import TABLE_X, TABLE_Y, TOOL_BEHAVIORS, ObjectInfo
from core.matching import nearest
from core.tool_relations import holdable, hooked
from services.common.client import Client, relay
from services.common.node import Node
from services.planner import execute as execution
from services.planner import plan as planning

POSITION = ("pos_x", "pos_y", "pos_z")


class Planner:
    def __init__(self, node: Node):
        self.node = node
        robot, instance = node.config.robot, node.config.worker_instance
        bus = Client(node.session, robot, instance, errors=relay)
        self.sim, self.perception = bus.sim, bus.perception
        self.concept, self.affordance = bus.concept, bus.affordance
        self.lock = threading.Lock()
        self._protos: tuple[str, planning.PlanPrototypes, list[str]] | None = None
        self._requests = itertools.count(1)
        self.progress = node.publisher(keys.planner_progress(robot), msg.PlannerProgress)
        node.rpc(
            msg.PLANNER_RPC, {msg.PlanRequest: self.handle_plan, msg.Execute: self.handle_execute}
        )

    # --- what the other services know ---------------------------------------------------

    def prototypes(self) -> tuple[planning.PlanPrototypes, list[str]]:
        """The effect prototypes in raw units, cached per concept model."""
        categories = self.concept.categories()
        with self.lock:
            if self._protos is not None and self._protos[0] == categories.model:
                return self._protos[1], self._protos[2]
        means, variances, consistent, members, names = [], [], [], [], []
        order = [c.name for c in categories.categories]
        for name in order:
            p = self.concept.prototype(kind="effect", name=name, members=True)
            span = np.array(p.span)
            means.append(np.array(p.means) * span)
            variances.append(np.array(p.variances) * span**2)
            consistent.append(np.array([c != "*" for c in p.string]))
            members.append(np.array(p.members).reshape(-1, len(span)) * span)
            names = p.features
        protos = planning.PlanPrototypes(
            order, np.array(means), np.array(variances), np.array(consistent), members,
            floor=planning.distances.VARIANCE_FLOOR * span**2,  # the concept's floor, raw units
        )  # fmt: skip
        with self.lock:
            self._protos = (categories.model, protos, names)
        return protos, names

    def predict(self, features: np.ndarray) -> dict[str, np.ndarray]:
        reply = self.affordance.predict(features=[float(v) for v in features])
        return {b: np.array(p) for b, p in reply.behaviors.items()}

    def predictor(self, tool: np.ndarray | None):
        """The planner's predictor: the six behaviors', and with a tool's features the
        tool pushes' beside them (the tool stays where it stands: it is put back)."""
        if tool is None:
            return self.predict
        held = [float(v) for v in tool]

        def both(features: np.ndarray) -> dict[str, np.ndarray]:
            out = self.predict(features)
            reply = self.affordance.predict_tools(features=[float(v) for v in features], tool=held)
            out.update({b: np.array(p) for b, p in reply.behaviors.items()})
            return out

        return both

    def target(self, object_id: int, field: str = "object") -> ObjectInfo:
        objects = self.sim.objects().objects
        on_table = [o for o in objects if o.on_table]
        if object_id == 0:
            if not on_table:
                raise NotFound(
                    "no object is on the table (the simulator's spawn op puts one there)",
                    field="object",
                )
            if len(on_table) != 1:
                raise BadRequest(
                    f"`object` is needed: {len(on_table)} objects are on the table "
                    f"(ids {[o.id for o in on_table]})",
                    "object",
                )
            return on_table[0]
        found = [o for o in objects if o.id == object_id]
        if not found:
            raise NotFound(
                f"no object {object_id}; objects: {[o.id for o in objects]}", field=field
            )
        return found[0]

    def perceive(self, obj: ObjectInfo, sim_time: float = 0.0) -> np.ndarray | None:
        """The perceived features of ``obj`` (the tracked object nearest its true position),
        or None when perception does not see it."""
        snap = self.perception.snapshot(frames=2, min_sim_time=sim_time, timeout=60)
        present = [o for o in snap.objects if o.presence > 0]
        seen = nearest(present, obj.pose.pos)  # None: what is seen there is something else
        return None if seen is None else np.array(seen.features)

    # --- goals --------------------------------------------------------------------------

    def goal(self, spec: msg.Goal, state: np.ndarray, names: list[str]) -> planning.PlanGoal:
        if isinstance(spec, msg.EffectGoal):
            return planning.PlanGoal(effect=spec.effect)
        ix, iy = names.index("pos_x"), names.index("pos_y")
        if isinstance(spec, msg.PositionGoal):
            x, y = spec.x, spec.y
        else:
            x, y = state[ix] + spec.dx, state[iy] + spec.dy
        if not (TABLE_X[0] <= x <= TABLE_X[1] and TABLE_Y[0] <= y <= TABLE_Y[1]):
            raise BadRequest(
                f"the goal ({x:.3f}, {y:.3f}) m is off the table "
                f"(x in {list(TABLE_X)}, y in {list(TABLE_Y)}): no plan can reach it",
                "goal",
            )
        return planning.PlanGoal(
            features=np.array([ix, iy]),
            values=np.array([x, y]),
            tolerance=np.full(2, spec.tolerance),
        )

    def _plan(self, req, state: np.ndarray, tool: np.ndarray | None = None):
        protos, names = self.prototypes()
        goal = self.goal(req.goal, state, names)
        return self._search(req, state, goal, protos, tool), goal, names, protos

    def _search(
        self,
        req,
        state: np.ndarray,
        goal: planning.PlanGoal,
        protos,
        tool: np.ndarray | None = None,
        avoid: frozenset[str] = frozenset(),
    ) -> planning.Plan:
        return planning.plan(
            state,
            goal,
            protos,
            self.predictor(tool),
            distance=req.distance,
            max_depth=req.max_depth,
            beam=req.beam,
            min_probability=req.min_probability,
            bounds=self._table_bounds(),
            avoid=avoid,
        )

    def _table_bounds(self) -> dict[int, tuple[float, float]]:
        """The table as bounds on the position features: a plan that would push the object
        off it is pruned (the object would fall, out of sight)."""
        with self.lock:
            names = self._protos[2] if self._protos is not None else []
        if "pos_x" not in names or "pos_y" not in names:
            return {}
        return {names.index("pos_x"): TABLE_X, names.index("pos_y"): TABLE_Y}

    @staticmethod
    def _position(state: np.ndarray, names: list[str]) -> list[float]:
        return [float(state[names.index(n)]) for n in POSITION]

    # --- handlers -----------------------------------------------------------------------

    def _start(self, req) -> tuple[ObjectInfo, np.ndarray]:
        """The object a request names and its perceived state (not_found when unseen)."""
        obj = self.target(req.object)
        state = self.perceive(obj)
        if state is None:
            raise NotFound(f"perception does not see object {obj.id}", field="object")
        return obj, state

    def _tool(self, req, obj: ObjectInfo) -> np.ndarray | None:
        """The perceived features of the tool a request offers (None: none offered)."""
        if not req.tool:
            return None
        if req.tool == obj.id:
            raise BadRequest(f"`tool` must be another object than object {obj.id}", "tool")
        tool = self.target(req.tool, "tool")
        features = self.perceive(tool)
        if features is None:
            raise NotFound(
                f"perception does not see the tool, object {tool.id}",
                field="tool",
            )  # fmt: skip
        return features

    def _offered(self, req, obj: ObjectInfo) -> list[tuple[int, np.ndarray | None]]:
        """(tool id, its perceived features) of what the request lets the robot hold: the
        tool it names (0, None: the hand alone); with ``choose_tool``, the hand alone first,
        then every other object on the table perception sees as one a hand could push with (a
        stick) or pull with (a hook)."""
        if req.choose_tool and req.tool:
            raise BadRequest("`choose_tool` chooses the tool: name none in `tool`", "choose_tool")
        if not req.choose_tool:
            return [(req.tool, self._tool(req, obj))]
        snap = self.perception.snapshot(frames=2, timeout=60)
        present = [o for o in snap.objects if o.presence > 0]
        out: list[tuple[int, np.ndarray | None]] = [(0, None)]
        for other in self.sim.objects().objects:
            seen = nearest(present, other.pose.pos) if other.on_table else None
            features = np.array(seen.features) if seen is not None else None
            if (
                other.id != obj.id
                and features is not None
                and (holdable(features) or hooked(features))
            ):
                out.append((other.id, features))
        return out

    def _choose(self, req, state: np.ndarray, offered):
        """The plan of each offered tool and the one kept: (tool id, its features, the plan
        search's result, the goal, the feature names, the prototypes, the options)."""
        tried = []
        for tool_id, features in offered:
            result, goal, names, protos = self._plan(req, state, features)
            tried.append((tool_id, features, result, goal, names, protos))
        options = [
            msg.ToolOption(tool=t[0], found=t[2].found, steps=len(t[2].steps),
                           probability=t[2].probability, remaining=t[2].remaining)
            for t in tried
        ]  # fmt: skip

        def rank(t) -> tuple:  # found first, then fewer steps and likelier; else nearer
            plan = t[2]
            if plan.found:
                return (0, len(plan.steps), -plan.probability)
            return (1, plan.remaining, 0.0)

        best = min(tried, key=rank)  # the first of equals: the hand alone is offered first
        return (*best, options if req.choose_tool else [])

    def handle_plan(self, req: msg.PlanRequest) -> msg.PlanReply:
        obj, state = self._start(req)
        tool_id, _, result, _, names, _, options = self._choose(req, state, self._offered(req, obj))
        return msg.PlanReply(
            found=result.found,
            steps=[
                msg.PlannedStep(
                    behavior=s.behavior,
                    effect=s.effect,
                    probability=s.probability,
                    distance=s.distance,
                    position=self._position(s.state, names),
                )
                for s in result.steps
            ],
            probability=result.probability,
            remaining=result.remaining,
            expanded=result.expanded,
            start=self._position(state, names),
            reason=result.reason,
            tool=tool_id,
            options=options,
        )

    def handle_execute(self, req: msg.Execute) -> msg.ExecuteReply:
        request_id = next(self._requests)
        obj, state = self._start(req)
        tool_id, tool, result, goal, names, protos, _ = self._choose(
            req, state, self._offered(req, obj)
        )
        if not result.found:  # the stream hears of the request's end all the same
            self.progress.publish(
                request=request_id, step=0, behavior="", planned="", observed="",
                replanned=False, done=True, success=False, reason=result.reason,
            )  # fmt: skip
            return msg.ExecuteReply(
                success=False,
                steps=[],
                replans=0,
                final=self._position(state, names),
                reason=result.reason,
                tool=tool_id,
            )
        count = itertools.count(1)

        def tell(step: execution.Executed) -> None:
            self.progress.publish(
                request=request_id,
                step=next(count),
                behavior=step.behavior,
                planned=step.planned,
                observed=step.observed,
                replanned=step.replanned,
            )

        outcome = execution.execute(
            _BusWorld(self, obj.id, req.distance, tool_id),
            state,
            goal,
            protos,
            result,
            lambda seen, avoid: self._search(req, seen, goal, protos, tool, avoid),
            max_replans=req.max_replans,
            pause=req.pause,
            check=req.check,
            on_step=tell,
        )
        self.progress.publish(
            request=request_id,
            step=len(outcome.steps),
            behavior="",
            planned="",
            observed="",
            replanned=False,
            done=True,
            success=outcome.success,
        )
        return msg.ExecuteReply(
            success=outcome.success,
            steps=[
                msg.TraceStep(
                    behavior=e.behavior,
                    planned=e.planned,
                    observed=e.observed,
                    label=e.label,
                    predicted=self._position(e.predicted, names),
                    before=self._position(e.before, names),
                    after=self._position(e.after, names),
                    replanned=e.replanned,
                )
                for e in outcome.steps
            ],
            replans=outcome.replans,
            final=self._position(outcome.final, names),
            reason=outcome.reason,
            tool=tool_id,
        )


class _BusWorld:
    """``execute``'s world over the bus: the simulator acts and settles, perception looks
    (the tracked object nearest the simulator's pose), the concept service categorises."""

    def __init__(self, planner: Planner, object_id: int, distance: str, tool: int = 0):
        self.planner, self.object_id, self.distance = planner, object_id, distance
        self.tool = tool

    def _look(self) -> np.ndarray | None:
        # frames rendered after this settle: one from before would show a stale table
        sim_time = self.planner.sim.settle(max_time=2.0).sim_time
        return self.planner.perceive(self.planner.target(self.object_id), sim_time)

    def act(self, behavior: str) -> tuple[str, np.ndarray | None]:
        sim = self.planner.sim
        if behavior in TOOL_BEHAVIORS:
            reply = sim.tool_act(
                behavior=behavior, object=self.object_id, tool=self.tool, timeout=120
            )
        else:
            reply = sim.act(behavior=behavior, object=self.object_id, timeout=120)
        return reply.effect, self._look()

    def look(self) -> np.ndarray | None:
        return self._look()

    def categorise(self, effect: np.ndarray) -> str:
        reply = self.planner.concept.categorise(distance=self.distance, effect=effect.tolist())
        return reply.category

    def wait(self, seconds: float) -> None:
        time.sleep(seconds)
