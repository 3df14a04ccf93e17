"""Language port -> parse (services.language.grammar), answer (services.language.answer,
bus-free) over the table and the robot as the other services know them.

The robot's knowledge of the table comes from the other services at question time: the
objects from the simulator, their features from a perception snapshot, their nouns and
adjectives from the concept service, what a behavior would do from the affordance
service, multi-step moves from the planner, how a move would go (adverbs) from the
concept service. Answers are sentences with the confidences
behind them; the structured meaning of each clause goes back too.
"""

from __future__ import annotations

import threading

import msgspec
import numpy as np

from bus_schema import language as msg
from bus_schema.errors import RequestError, RpcError
from bus_schema.planner import EffectGoal, OffsetGoal
from core.matching import nearest
from core.vocabulary import PAIRS
from services.common.client import Client
from services.common.node import Node
from services.language import grammar, lexicon
from services.language.answer import Answerer, Refusal, Seen, meaning_map

#: the adverb model the answers use: the appearance (S) was above the affordance vector
#: (A48) for every adverb and behavior on the 2026-12-16 run (docs/results.md)
ADVERB_MODEL = "S"


def refuse(exc: RpcError) -> Exception:
    """A dependency's failure, told to the user as the robot's own refusal."""
    return Refusal(f"I cannot ask {exc.key}: {exc.message}")


class Language:
    def __init__(self, node: Node, noun_model: str = "A48-NL", adjective_model: str = "A48-AL"):
        self.node = node
        robot, instance = node.config.robot, node.config.worker_instance
        bus = Client(node.session, robot, instance, errors=refuse)
        self.sim, self.perception = bus.sim, bus.perception
        self.concept, self.affordance = bus.concept, bus.affordance
        self.planner = Client(node.session, robot).planner  # its errors are told, not raised
        self.noun_model, self.adjective_model = noun_model, adjective_model
        self.lock = threading.Lock()
        self.answerer = Answerer(_BusRobot(self))
        self._seen_key: tuple = ()
        self._seen_features: dict[int, np.ndarray] = {}
        node.rpc(msg.LANGUAGE_RPC, {msg.Ask: self.handle_ask, msg.OddOneOut: self.handle_odd})

    # --- the table ----------------------------------------------------------------------

    def _looks(self, objects: list[dict], sim_time: float) -> dict[int, np.ndarray]:
        """Perception's feature vector of each object on the table (by simulator id), from
        a fresh snapshot; while the table is unchanged since the last look (the same
        objects at the same poses), the features of that look, so that questions about an
        unchanged table get the same answers (and no new snapshot). The snapshot is of a frame
        at ``sim_time`` or later: the Kinect's view of this table, not of the one before."""
        key = tuple(
            (o.id, o.name, *np.round(o.pose.pos, 4), *np.round(o.pose.orn, 4)) for o in objects
        )
        with self.lock:
            if key == self._seen_key:
                return self._seen_features
        snap = self.perception.snapshot(frames=1, min_sim_time=sim_time, timeout=60)
        present = [o for o in snap.objects if o.presence > 0]
        features = {}
        for obj in objects:
            near = nearest(present, obj.pose.pos)
            if near is not None:
                features[obj.id] = np.array(near.features)
        with self.lock:
            self._seen_key, self._seen_features = key, features
        return features

    def scene(self) -> list[Seen]:
        reply = self.sim.objects()
        objects = [o for o in reply.objects if o.on_table]
        if not objects:
            return []
        looks = self._looks(objects, reply.sim_time)
        out = []
        for obj in objects:
            x, y = obj.pose.pos[:2]
            seen = Seen(obj.id, (x, y), looks.get(obj.id))
            if seen.features is not None:
                answer = msgspec.to_builtins(
                    self.concept.classify(features=seen.features.tolist()).targets
                )
                guess = answer.get("noun", {}).get(self.noun_model)
                if guess:
                    seen.noun = (guess["label"], guess["confidence"])
                for pair in PAIRS:
                    guess = answer.get(pair, {}).get(self.adjective_model)
                    if guess:
                        seen.adjectives[pair] = (guess["label"], guess["confidence"])
            out.append(seen)
        return out

    # --- the port -----------------------------------------------------------------------

    def handle_ask(self, req: msg.Ask) -> msg.AskReply:
        try:
            meanings = grammar.parse(req.text)
        except grammar.UnknownWords as exc:
            known = lexicon.vocabulary()
            text = (
                f"I do not know the word{'s' if len(exc.words) > 1 else ''} "
                f"{', '.join(repr(w) for w in exc.words)}. I know the nouns "
                f"{', '.join(known['nouns'])}; the adjectives {', '.join(known['adjectives'])}; "
                f"the verbs {', '.join(known['verbs'])}."
            )
            return msg.AskReply(answer=text, status="unknown_words", unknown=exc.words)
        except grammar.NotUnderstood as exc:
            return msg.AskReply(
                answer=f"{exc}. Ask me, say, 'what is object 1?' or 'push the ball left'.",
                status="not_understood",
            )
        answer, status, clauses = self.answerer.ask(meanings, self.scene)
        return msg.AskReply(
            answer=answer,
            status=status,
            clauses=[
                msg.Clause(kind=m.kind, status=st, meaning=meaning_map(m), answer=text)
                for m, st, text in clauses
            ],
        )

    def handle_odd(self, req: msg.OddOneOut) -> msg.OddOneOutReply:
        try:
            scene = self.scene()
            if req.objects:
                ids = {s.id for s in scene}
                missing = [i for i in req.objects if i not in ids]
                if missing:
                    raise RequestError(
                        f"no object {missing[0]} on the table (there are {sorted(ids)})",
                        field="objects", code="not_found",
                    )  # fmt: skip
                scene = [s for s in scene if s.id in set(req.objects)]
            seen_count = sum(s.features is not None for s in scene)
            if seen_count < 3:
                raise RequestError(
                    f"the odd one out needs 3 objects or more that perception sees; it sees "
                    f"{seen_count} of {len(scene)}",
                    field="objects", code="conflict",
                )  # fmt: skip
            seen, verdict = self.answerer.judge_odd(scene)
        except Refusal as exc:  # a service it needs cannot answer (nothing learned yet)
            raise RequestError(str(exc), code="not_ready") from None
        return msg.OddOneOutReply(
            odd=-1 if verdict.odd is None else seen[verdict.odd].id,
            answer=self.answerer.odd_text(seen, verdict),
            objects=[
                msg.OddScore(
                    id=s.id,
                    score=score,
                    standouts=[
                        msg.Standout(key=a.key, kind=a.kind, value=a.value, others=shared)
                        for a, shared in why
                    ],
                )
                for s, score, why in zip(seen, verdict.scores, verdict.reasons, strict=True)
            ],
            naming={"noun": self.noun_model, "adjective": self.adjective_model},
        )


class _BusRobot:
    """The answerer's robot over the bus: the affordance service predicts, the simulator
    acts, the planner moves and plans."""

    def __init__(self, language: Language):
        self.language = language

    def effects(self, features: np.ndarray) -> dict[str, np.ndarray]:
        reply = self.language.affordance.predict(features=features.tolist())
        return {b: np.array(p) for b, p in reply.behaviors.items()}

    def do(self, behavior: str, object_id: int) -> str:
        sim = self.language.sim
        effect = sim.act(behavior=behavior, object=object_id, timeout=120).effect
        sim.settle(max_time=2.0)
        return effect

    def tool_effects(self, features: np.ndarray, tool: np.ndarray) -> dict[str, np.ndarray]:
        reply = self.language.affordance.predict_tools(
            features=features.tolist(), tool=tool.tolist()
        )
        return {b: np.array(p) for b, p in reply.behaviors.items()}

    def do_with(self, behavior: str, object_id: int, tool_id: int) -> str:
        sim = self.language.sim
        effect = sim.tool_act(behavior=behavior, object=object_id, tool=tool_id, timeout=120).effect
        sim.settle(max_time=2.0)
        return effect

    def move(
        self, object_id: int, dx: float, dy: float, tool_id: int = 0
    ) -> tuple[bool, list[str], str]:
        goal = OffsetGoal(dx=dx, dy=dy, tolerance=0.06)
        try:
            reply = self.language.planner.execute(
                object=object_id, goal=goal, tool=tool_id, timeout=600
            )
        except RpcError as exc:
            raise Refusal(exc.message) from None
        return reply.success, [s.behavior for s in reply.steps], reply.reason

    def adverbs(self, features: np.ndarray, behavior: str) -> dict[str, tuple[str, float]]:
        reply = self.language.concept.adverbs(features=features.tolist(), behavior=behavior)
        return {
            pair: (guesses[ADVERB_MODEL].label, guesses[ADVERB_MODEL].confidence)
            for pair, guesses in reply.words.items()
            if ADVERB_MODEL in guesses
        }

    def compare(self, a: np.ndarray, b: np.ndarray, adjective: str) -> dict[str, float]:
        concept = self.language.concept  # its errors come back as the robot's refusals
        return concept.compare(a=a.tolist(), b=b.tolist(), adjective=adjective).probability

    def plan_effect(self, object_id: int, effect: str) -> list[str]:
        try:
            reply = self.language.planner.plan(object=object_id, goal=EffectGoal(effect=effect))
        except RpcError:
            return []
        return [s.behavior for s in reply.steps] if reply.found else []
