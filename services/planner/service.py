"""Planner ports -> services.planner.plan over the other services' models, through the bus.

Everything the planner knows comes from other services at request time: the effect
prototypes (and, for d_e, their members) from the concept service, behavior effect
probabilities from the affordance service, the object's features from a perception
snapshot, the object's pose and the table from the simulator. Execution runs each step
through the simulator (act, settle), perceives the effect, categorises it with the
concept service, and re-plans on a surprise.
"""

from __future__ import annotations

import itertools
import threading
import time

import numpy as np

from bus_schema import keys
from bus_schema import planner as msg
from bus_schema.errors import BadRequest, NotFound, RequestError
from bus_schema.sim import EFFECTS, TABLE_X, TABLE_Y, ObjectInfo
from core.matching import nearest
from services.common.client import Client, relay
from services.common.node import Node
from services.planner import plan as planning

POSITION = ("pos_x", "pos_y", "pos_z")
SURPRISE = 0.03  # m: the least miss (or move by hand) that counts as a surprise
MAX_STEPS = 10  # behaviors one execute runs at most, re-plans included


class Planner:
    def __init__(self, node: Node):
        self.node = node
        robot, instance = node.config.robot, node.config.worker_instance
        bus = Client(node.session, robot, instance, errors=relay)
        self.sim, self.perception = bus.sim, bus.perception
        self.concept, self.affordance = bus.concept, bus.affordance
        self.lock = threading.Lock()
        self._protos: tuple[str, planning.Prototypes, list[str]] | None = None
        self._requests = itertools.count(1)
        self.progress = node.publisher(keys.planner_progress(robot), msg.PlannerProgress)
        node.rpc(
            msg.PLANNER_RPC, {msg.PlanRequest: self.handle_plan, msg.Execute: self.handle_execute}
        )

    # --- what the other services know ---------------------------------------------------

    def prototypes(self) -> tuple[planning.Prototypes, list[str]]:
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
        protos = planning.Prototypes(
            order, np.array(means), np.array(variances), np.array(consistent), members,
            floor=planning.distances.VARIANCE_FLOOR * span**2,  # the concept's floor, raw units
        )  # fmt: skip
        with self.lock:
            self._protos = (categories.model, protos, names)
        return protos, names

    def predict(self, features: np.ndarray) -> dict[str, np.ndarray]:
        reply = self.affordance.predict(features=[float(v) for v in features])
        return {b: np.array(p) for b, p in reply.behaviors.items()}

    def target(self, object_id: int) -> ObjectInfo:
        objects = self.sim.objects().objects
        on_table = [o for o in objects if o.on_table]
        if object_id == 0:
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
                f"no object {object_id}; objects: {[o.id for o in objects]}", field="object"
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

    def goal(self, spec: msg.Goal, state: np.ndarray, names: list[str]) -> planning.Goal:
        if spec.kind == "effect":
            if spec.effect not in EFFECTS:
                raise NotFound(
                    f"unknown effect {spec.effect!r}; effects: {list(EFFECTS)}", field="goal.effect"
                )
            return planning.Goal(effect=spec.effect)
        ix, iy = names.index("pos_x"), names.index("pos_y")
        if spec.kind == "position":
            x, y = spec.x, spec.y
        else:
            x, y = state[ix] + spec.dx, state[iy] + spec.dy
        if not (TABLE_X[0] <= x <= TABLE_X[1] and TABLE_Y[0] <= y <= TABLE_Y[1]):
            raise BadRequest(
                f"the goal ({x:.3f}, {y:.3f}) m is off the table "
                f"(x in {list(TABLE_X)}, y in {list(TABLE_Y)}): no plan can reach it",
                "goal",
            )
        return planning.Goal(
            features=np.array([ix, iy]),
            values=np.array([x, y]),
            tolerance=np.full(2, spec.tolerance),
        )

    def _plan(self, req, state: np.ndarray):
        protos, names = self.prototypes()
        goal = self.goal(req.goal, state, names)
        return self._search(req, state, goal, protos), goal, names, protos

    def _search(self, req, state: np.ndarray, goal: planning.Goal, protos) -> planning.Plan:
        return planning.plan(
            state,
            goal,
            protos,
            self.predict,
            distance=req.distance,
            max_depth=req.max_depth,
            beam=req.beam,
            min_probability=req.min_probability,
            bounds=self._table_bounds(),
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

    def handle_plan(self, req: msg.PlanRequest) -> msg.PlanReply:
        obj = self.target(req.object)
        state = self.perceive(obj)
        if state is None:
            raise RequestError(
                f"perception does not see object {obj.id}", code="not_found", field="object"
            )
        result, _, names, _ = self._plan(req, state)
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
        )

    def handle_execute(self, req: msg.Execute) -> msg.ExecuteReply:
        request_id = next(self._requests)
        obj = self.target(req.object)
        state = self.perceive(obj)
        if state is None:
            raise RequestError(
                f"perception does not see object {obj.id}", code="not_found", field="object"
            )
        result, goal, names, protos = self._plan(req, state)
        trace: list[msg.TraceStep] = []
        replans, queue, replanned = 0, list(result.steps), False
        if not result.found:
            return msg.ExecuteReply(
                success=False,
                steps=[],
                replans=0,
                final=self._position(state, names),
                reason=result.reason,
            )
        reason, executed = "", 0
        while queue:
            if executed >= MAX_STEPS:
                reason = f"stopped after {MAX_STEPS} steps"
                break
            step = queue.pop(0)
            executed += 1
            act = self.sim.act(behavior=step.behavior, object=obj.id, timeout=120)
            t1 = self.sim.settle(max_time=2.0).sim_time
            obj = self.target(obj.id)
            after = self.perceive(obj, t1)
            seen_after = after if after is not None else np.zeros_like(state)
            # the thesis's check (the observed effect's category), reported beside the step;
            # the step itself is judged by where the object went
            category = self.concept.categorise(
                distance=req.distance, effect=(seen_after - state).tolist()
            )
            observed = category.category
            trace.append(
                msg.TraceStep(
                    behavior=step.behavior,
                    planned=step.effect,
                    observed=observed,
                    label=act.effect,
                    predicted=self._position(step.state, names),
                    before=self._position(state, names),
                    after=self._position(seen_after, names),
                    replanned=replanned,
                )
            )
            self.progress.publish(
                request=request_id,
                step=len(trace),
                behavior=step.behavior,
                planned=step.effect,
                observed=observed,
                replanned=replanned,
            )
            replanned = False
            if after is None:
                reason = "the object is out of sight"
                break
            state = after
            if self._reached(goal, state, trace):
                break  # the goal holds: the rest of the plan is not needed
            if goal.effect:
                off_course = observed != step.effect
            else:
                miss = float(np.linalg.norm(state[goal.features] - step.state[goal.features]))
                off_course = miss > self._bound(protos, step.effect, goal)
            surprised_by_hand = False
            if req.pause:
                time.sleep(req.pause)
                # a fresh look: frames rendered after this settle (one from before the pause
                # would show the object where the step left it, whatever happened since)
                t2 = self.sim.settle(max_time=2.0).sim_time
                obj = self.target(obj.id)
                moved = self.perceive(obj, t2)
                if moved is not None:
                    shift = (
                        np.linalg.norm(moved[goal.features] - state[goal.features])
                        if goal.features.size
                        else 0.0
                    )
                    surprised_by_hand = shift > SURPRISE
                    state = moved
                    if self._reached(goal, state, trace):
                        break
            # re-plan from what is seen when the object is not where the step said (further
            # than that effect's own spread), was moved, or the plan is done short of the goal
            if off_course or surprised_by_hand or not queue:
                if replans >= req.max_replans:
                    reason = f"gave up after {replans} re-plans"
                    break
                replans += 1
                again = self._search(req, state, goal, protos)
                if again.found and not again.steps:
                    queue = []
                    break
                if not again.found:
                    reason = f"re-plan failed: {again.reason}"
                    break
                queue, replanned = list(again.steps), True
        success = self._reached(goal, state, trace)
        if not success and not reason:
            reason = "the plan ran out before the goal held"
        self.progress.publish(
            request=request_id,
            step=len(trace),
            behavior="",
            planned="",
            observed="",
            replanned=False,
            done=True,
            success=success,
        )
        return msg.ExecuteReply(
            success=success,
            steps=trace,
            replans=replans,
            final=self._position(state, names),
            reason=reason,
        )

    @staticmethod
    def _bound(protos: planning.Prototypes, effect: str, goal: planning.Goal) -> float:
        """How far from its predicted place an object may end after ``effect`` and still be
        on plan: twice the effect's own spread on the goal's features (its prototype's
        variances), at least ``SURPRISE``."""
        var = protos.variances[protos.index(effect)][goal.features]
        return max(SURPRISE, 2.0 * float(np.sqrt(var.sum())))

    @staticmethod
    def _reached(goal: planning.Goal, state: np.ndarray, trace) -> bool:
        if goal.effect:
            return bool(trace) and trace[-1].observed == goal.effect
        left = np.abs(goal.values - state[goal.features])
        return bool(np.all(left <= goal.tolerance))
