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
from collections.abc import Callable

import numpy as np

from bus_schema import concept as msg_concept
from bus_schema import language as msg
from bus_schema.errors import NotFound, NotReady, RequestError, RpcError
from bus_schema.planner import EffectGoal, OffsetGoal
from core.vocabulary import PAIRS
from services.common.client import Client
from services.common.node import Node
from services.language import grammar, lexicon, spelling, suggest, views
from services.language.answer import Answerer, Refusal, Seen
from services.language.terms import TELL

#: name objects with the models the learner chose by objects never seen (per target)
AUTO = "auto"
#: the adverb model the answers use: the appearance (S) was above the affordance vector
#: (A48) for every adverb and behavior on the 2026-12-16 run (docs/results.md)
ADVERB_MODEL = "S"


def refuse(exc: RpcError) -> Exception:
    """A dependency's failure, told to the user as the robot's own refusal."""
    return Refusal(f"I cannot ask {exc.key}: {exc.message}")


class Language:
    def __init__(self, node: Node, noun_model: str = AUTO, adjective_model: str = AUTO):
        self.node = node
        robot, instance = node.config.robot, node.config.worker_instance
        bus = Client(node.session, robot, instance, errors=refuse)
        self.sim, self.perception = bus.sim, bus.perception
        self.concept, self.affordance = bus.concept, bus.affordance
        self.planner = Client(node.session, robot).planner  # its errors are told, not raised
        self.noun_model, self.adjective_model = noun_model, adjective_model
        self.lock = threading.Lock()
        # one conversation: "it", "again", a question back and the history are the
        # answerer's, so one ask at a time (the RPC port answers on several threads)
        self.conversing = threading.Lock()
        self.answerer = Answerer(_BusRobot(self))
        self._named_last: list[msg.Named] = []  # the table as the last answer saw it
        self._seen_key: tuple = ()
        self._seen_features: dict[int, np.ndarray | None] = {}
        self._seen_boxes: dict[int, tuple[int, list[float]]] = {}  # id -> (track, box)
        self.tracks = views.Tracks()
        self._used: dict[str, str] = {}  # target -> the model the last look named with
        self._resets = -1  # the simulator's reset count at the last look
        node.rpc(
            msg.LANGUAGE_RPC,
            {
                msg.Ask: self.handle_ask,
                msg.OddOneOut: self.handle_odd,
                msg.Table: self.handle_table,
            },
        )

    # --- the table ----------------------------------------------------------------------

    def _looks(self, objects: list, sim_time: float) -> dict[int, np.ndarray | None]:
        """What perception sees of each object on the table now (by simulator id): its
        feature vector, or None when it sees nothing of it alone (``views.match``). While
        the table is unchanged since the last look (the same objects at the same poses),
        the features of that look, so that questions about an unchanged table get the
        same answers (and no new snapshot). The snapshot is of a frame at ``sim_time`` or
        later: the Kinect's view of this table, not of the one before. Each new look adds
        a view to every object's track (``views.Tracks``)."""
        key = tuple(
            (o.id, o.name, *np.round(o.pose.pos, 4), *np.round(o.pose.orn, 4)) for o in objects
        )
        with self.lock:
            if key == self._seen_key:
                return self._seen_features
        snap = self.perception.snapshot(frames=1, min_sim_time=sim_time, timeout=60)
        present = [o for o in snap.objects if o.presence > 0]
        matched = views.match([o.pose.pos[:2] for o in objects], present)
        seen = {(o.id, o.name): m for o, m in zip(objects, matched, strict=True)}
        with self.lock:
            self.tracks.update(seen)
            self._seen_key = key
            self._seen_features = {
                k[0]: None if m is None else np.array(m.features) for k, m in seen.items()
            }
            self._seen_boxes = {k[0]: (m.id, list(m.box)) for k, m in seen.items() if m}
            return self._seen_features

    def _names(self, object_id: tuple) -> msg_concept.ClassifyReply | None:
        """The concept service's words for an object (its id and name: a table reset may
        give a new object an old id), fused over its track's views; asked anew each time,
        so a model learned again answers at once. None when it has no view yet."""
        with self.lock:
            track = self.tracks.get(object_id)
            rows = None if track is None else [v.tolist() for v in track.views]
        return None if rows is None else self.concept.classify(views=rows)

    def _model(self, reply, target: str) -> str:
        configured = self.noun_model if target == "noun" else self.adjective_model
        default = "A48-NL" if target == "noun" else "A48-AL"  # a model from before the choice
        model = reply.naming.get(target, default) if configured == AUTO else configured
        with self.lock:
            self._used[target] = model
        return model

    def naming(self) -> dict[str, str]:
        """The naming setting, and per target the model the last look used."""
        with self.lock:
            used = dict(self._used)
        return {"noun": self.noun_model, "adjective": self.adjective_model, **{
            f"used:{t}": m for t, m in used.items()}}  # fmt: skip

    def named(self, scene: list[Seen]) -> list[msg.Named]:
        with self.lock:
            boxes = dict(self._seen_boxes)
        return [
            msg.Named(
                id=s.id,
                noun=s.said_noun(),
                confidence=s.noun[1],
                certainty=s.noun_certainty(),
                alternative=s.noun_alt[0],
                adjectives={p: w for p, (w, _) in s.adjectives.items()},
                confidences={p: c for p, (_, c) in s.adjectives.items()},
                views=s.views if (s.features is not None or s.stale) else 0,
                stale=s.stale,
                track=boxes[s.id][0] if s.id in boxes else -1,
                box=boxes[s.id][1] if s.id in boxes else [],
            )
            for s in scene
        ]

    def scene(self, notes: list[str] | None = None) -> list[Seen]:
        """The objects on the table with their words. ``notes``: when given, the concept
        service's refusal (nothing learned yet) is added to it and the objects come back
        without words, instead of raising."""
        reply = self.sim.objects()
        with self.lock:
            if reply.resets != self._resets:  # the world was reset: a new table
                self.tracks, self._seen_key = views.Tracks(), ()
                self.answerer.deeds.clear()  # its ids name other objects now
            self._resets = reply.resets
        objects = [o for o in reply.objects if o.on_table]
        if not objects:
            return []
        looks = self._looks(objects, reply.sim_time)
        with self.lock:
            self.tracks.keep({(o.id, o.name) for o in objects})
            boxes = dict(self._seen_boxes)
        out = []
        for obj in objects:
            x, y = obj.pose.pos[:2]
            seen = Seen(obj.id, (x, y), looks.get(obj.id))
            if seen.features is not None and obj.id in boxes:  # where perception sees it
                seen.at = (float(boxes[obj.id][1][0]), float(boxes[obj.id][1][1]))
            try:
                answer = self._names((obj.id, obj.name))
            except Refusal as exc:
                if notes is None:
                    raise
                notes.append(str(exc))
                answer = None
            if answer is not None:
                track = self.tracks.get((obj.id, obj.name))
                seen.stale, seen.views = seen.features is None, len(track.views) if track else 0
                for target in ("noun", *PAIRS):
                    guess = answer.targets.get(target, {}).get(self._model(answer, target))
                    if not guess:
                        continue
                    p = guess.probabilities
                    with self.lock:
                        said = track.said.get(target) if track else None
                        word = views.keep_said(said, p, TELL)
                        if track:
                            track.said[target] = word
                    if target != "noun":
                        seen.adjectives[target] = (word, p[word])
                        continue
                    seen.noun = (word, p[word])
                    rivals = sorted(((q, c) for c, q in p.items() if c != word), reverse=True)
                    if rivals:
                        seen.noun_alt = (rivals[0][1], rivals[0][0])
            out.append(seen)
        return out

    def _scene_seen(self, seen: list) -> Callable[[], list[Seen]]:
        """``scene``, keeping the last table it returned in ``seen`` (for the reply)."""

        def look() -> list[Seen]:
            table = self.scene()
            seen[:] = table
            return table

        return look

    # --- the port -----------------------------------------------------------------------

    def handle_ask(self, req: msg.Ask) -> msg.AskReply:
        """An ask waits for the one before it to be answered (and what it asked done)."""
        with self.conversing:
            return self._ask(req)

    def _ask(self, req: msg.Ask) -> msg.AskReply:
        try:
            meanings, reading = grammar.understand(req.text)
        except grammar.UnknownWords as exc:
            known = lexicon.vocabulary()
            nearest = {w: spelling.nearest_known(w) for w in exc.words[:10]}
            near = "; ".join(f"{w!r}: {' or '.join(ws)}?" for w, ws in nearest.items())
            text = (
                f"I do not know the word{'s' if len(exc.words) > 1 else ''} "
                f"{', '.join(repr(w[:40]) for w in exc.words[:10])} (nearest I know: {near}). "
                f"I know the nouns {', '.join(known['nouns'])}; the adjectives "
                f"{', '.join(known['adjectives'])}; the verbs {', '.join(known['verbs'])}."
            )
            return msg.AskReply(
                answer=text, status="unknown_words", unknown=exc.words, nearest=nearest,
                conversation=self._conversation(), suggestions=self._suggest(req.text, nearest),
            )  # fmt: skip
        except grammar.NotUnderstood as exc:
            return msg.AskReply(
                answer=f"{exc}. Ask me, say, 'what is object 1?' or 'push the ball left'.",
                status="not_understood", conversation=self._conversation(),
                suggestions=self._suggest(req.text),
            )  # fmt: skip
        last: list[Seen] = []
        answer, status, clauses = self.answerer.ask(meanings, self._scene_seen(last), reading.text)
        if reading.corrected:
            read_as = ", ".join(f"{w!r} as {c!r}" for w, c in reading.corrected.items())
            answer = f"(I read {read_as}.) {answer}"
        objects = self.named(last)
        if objects:
            self._named_last = objects
        return msg.AskReply(
            answer=answer,
            status=status,
            corrected=reading.corrected,
            objects=objects,
            clauses=[
                msg.Clause(kind=m.kind, status=st, meaning=m, answer=text)
                for m, st, text in clauses
            ],
            conversation=self._conversation(),
            suggestions=self._suggest("") if status == "refused" else [],
        )

    def _conversation(self) -> msg.Conversation:
        a = self.answerer
        return suggest.conversation(a.it, a.last, a.pending)

    def _suggest(self, text: str, nearest: dict[str, list[str]] | None = None) -> list[str]:
        """Sentences to try after a miss, about the table as the last answer saw it."""
        return suggest.suggestions(text, nearest or {}, self._named_last)

    def handle_table(self, _: msg.Table) -> msg.TableReply:
        notes: list[str] = []
        try:
            scene = self.scene(notes)
        except Refusal as exc:  # the simulator or perception cannot answer
            raise RequestError(str(exc), code="unavailable") from None
        note = notes[0] if notes else ""
        return msg.TableReply(objects=self.named(scene), note=note, naming=self.naming())

    def handle_odd(self, req: msg.OddOneOut) -> msg.OddOneOutReply:
        try:
            scene = self.scene()
            if req.objects:
                ids = {s.id for s in scene}
                missing = [i for i in req.objects if i not in ids]
                if missing:
                    raise NotFound(
                        f"no object {missing[0]} on the table (there are {sorted(ids)})", "objects"
                    )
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
            raise NotReady(str(exc)) from None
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
            naming=self.naming(),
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
