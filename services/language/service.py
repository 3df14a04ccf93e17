"""Language port -> parse (services.language.grammar), resolve, answer through the bus.

The robot's knowledge of the table comes from the other services at question time: the
objects from the simulator, their features from a perception snapshot, their nouns and
adjectives from the concept service, what a behavior would do from the affordance
service, multi-step moves from the planner. Answers are sentences with the confidences
behind them; the structured meaning of each clause goes back too.
"""

from __future__ import annotations

import dataclasses
import threading

import msgspec
import numpy as np

from bus_schema import language as msg
from bus_schema.errors import RpcError
from bus_schema.planner import Goal
from bus_schema.sim import BEHAVIORS, EFFECTS
from core.matching import nearest
from core.vocabulary import PAIR_OF, PAIRS
from services.common.client import Client
from services.common.node import Node
from services.language import grammar

EFFECT_WORDS = {
    "moved-left": "move left",
    "moved-right": "move right",
    "moved-forward": "move forward",
    "pulled": "come closer",
    "grasped": "be grasped",
    "knocked": "fall over",
    "disappeared": "disappear",
    "no-change": "not change",
}
PAST = {
    "moved-left": "it moved left",
    "moved-right": "it moved right",
    "moved-forward": "it moved forward",
    "pulled": "it came closer",
    "grasped": "I got it",
    "knocked": "it fell over",
    "disappeared": "it is gone",
    "no-change": "nothing changed",
}
STEP = 0.20  # m: "move it left" moves it this far
OFFSETS = {"left": (0.0, -STEP), "right": (0.0, STEP), "forward": (-STEP, 0.0), "back": (STEP, 0.0)}


@dataclasses.dataclass
class Seen:
    """An object on the table as the robot knows it."""

    id: int
    position: tuple[float, float]
    features: np.ndarray | None
    noun: tuple[str, float] = ("thing", 0.0)
    adjectives: dict[str, tuple[str, float]] = dataclasses.field(default_factory=dict)

    def description(self) -> str:
        words = [self.adjectives[p][0] for p in PAIRS if p in self.adjectives] + [self.noun[0]]
        article = "an" if words[0][0] in "aeiou" else "a"
        return f"object {self.id} ({article} {' '.join(words)})"

    def has(self, adjective: str) -> bool:
        pair = PAIR_OF[adjective]
        return pair in self.adjectives and self.adjectives[pair][0] == adjective


class Clarify(Exception):
    """The sentence needs an answer from the user first (an ambiguous reference, say)."""


class Refusal(Exception):
    """Nothing to do: say why (no such object, nothing learned yet ...)."""


def percent(p: float) -> str:
    return f"{100 * p:.0f} %"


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
        self.it: int | None = None  # the object "it" refers to
        self._seen_key: tuple = ()
        self._seen_features: dict[int, np.ndarray] = {}
        node.rpc(msg.LANGUAGE_RPC, {msg.Ask: self.handle_ask})

    # --- the table ----------------------------------------------------------------------

    def _looks(self, objects: list[dict]) -> dict[int, np.ndarray]:
        """Perception's feature vector of each object on the table (by simulator id), from
        a fresh snapshot; while the table is unchanged since the last look (the same
        objects at the same poses), the features of that look, so that questions about an
        unchanged table get the same answers (and no new snapshot)."""
        key = tuple(
            (o.id, o.name, *np.round(o.pose.pos, 4), *np.round(o.pose.orn, 4)) for o in objects
        )
        with self.lock:
            if key == self._seen_key:
                return self._seen_features
        snap = self.perception.snapshot(frames=1, timeout=60)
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
        objects = [o for o in self.sim.objects().objects if o.on_table]
        if not objects:
            return []
        looks = self._looks(objects)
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

    def resolve(self, ref: grammar.Ref, scene: list[Seen]) -> Seen:
        if ref.number is not None:
            found = [s for s in scene if s.id == ref.number]
            if not found:
                ids = ", ".join(str(s.id) for s in scene) or "none"
                raise Refusal(f"There is no object {ref.number} on the table (objects: {ids}).")
            return self._remember(found[0])
        if ref.it:
            found = [s for s in scene if s.id == self.it]
            if not found:
                raise Refusal("I do not know what 'it' is: name an object first.")
            return found[0]
        found = [s for s in scene if not ref.noun or s.noun[0] == ref.noun]  # "the tall one"
        found = [s for s in found if all(s.has(a) for a in ref.adjectives)]
        if not found:
            seen = "; ".join(s.description() for s in scene) or "nothing"
            raise Refusal(
                f"I see no {' '.join([*ref.adjectives, ref.noun or 'one'])}. I see: {seen}."
            )
        if len(found) > 1:
            options = "; ".join(s.description() for s in found)
            raise Clarify(f"Which {ref.noun or 'one'} do you mean: {options}?")
        return self._remember(found[0])

    def _remember(self, seen: Seen) -> Seen:
        with self.lock:
            self.it = seen.id
        return seen

    def _needs_features(self, seen: Seen) -> np.ndarray:
        if seen.features is None:
            raise Refusal(f"I cannot see object {seen.id} from here.")
        return seen.features

    def effects(self, seen: Seen) -> dict[str, np.ndarray]:
        features = self._needs_features(seen)
        reply = self.affordance.predict(features=features.tolist())
        return {b: np.array(p) for b, p in reply.behaviors.items()}

    # --- answers ------------------------------------------------------------------------

    def answer(self, meaning: grammar.Meaning, scene: list[Seen]) -> str:
        kind = meaning.kind
        if kind == "which":
            if meaning.adjective:
                hits = [s for s in scene if s.has(meaning.adjective)]
                word = meaning.adjective
                conf = [s.adjectives[PAIR_OF[word]][1] for s in hits]
            else:
                hits = [s for s in scene if s.noun[0] == meaning.noun]
                word = f"{meaning.noun}es" if meaning.noun == "box" else f"{meaning.noun}s"
                conf = [s.noun[1] for s in hits]
            if not hits:
                return f"None of the objects on the table is {word}."
            listed = ", ".join(
                f"object {s.id} ({percent(c)})" for s, c in zip(hits, conf, strict=True)
            )
            return f"{'These are' if len(hits) > 1 else 'This is'} {word}: {listed}."
        seen = self.resolve(meaning.ref, scene)
        if kind == "what_is":
            self._needs_features(seen)
            parts = [f"{seen.noun[0]} {percent(seen.noun[1])}"]
            parts += [
                f"{seen.adjectives[p][0]} {percent(seen.adjectives[p][1])}"
                for p in PAIRS
                if p in seen.adjectives
            ]
            return (
                f"Object {seen.id} is {seen.description()[len(f'object {seen.id} (') : -1]} "
                f"({', '.join(parts)})."
            )
        if kind == "is_adj":
            self._needs_features(seen)
            pair = PAIR_OF[meaning.adjective]
            if pair not in seen.adjectives:
                raise Refusal(f"I have not learned {pair} yet.")
            label, conf = seen.adjectives[pair]
            yes = label == meaning.adjective
            return f"{'Yes' if yes else 'No'}: object {seen.id} is {label} ({percent(conf)})."
        if kind == "what_happens":
            per = self.effects(seen)
            behaviors = self._behaviors(meaning.behavior)
            lines = []
            for b in behaviors:
                p = per[b]
                order = np.argsort(p)[::-1]
                first, second = order[0], order[1]
                text = (
                    f"if I {b} object {seen.id}, it will most likely "
                    f"{EFFECT_WORDS[EFFECTS[first]]} ({percent(p[first])})"
                )
                if p[second] >= 0.1:
                    text += f", or {EFFECT_WORDS[EFFECTS[second]]} ({percent(p[second])})"
                lines.append(text)
            text = "; ".join(lines)
            return text[0].upper() + text[1:] + "."
        if kind == "what_can":
            per = self.effects(seen)
            column = EFFECTS.index(meaning.effect)
            ranked = sorted(((float(p[column]), b) for b, p in per.items()), reverse=True)
            p, b = ranked[0]
            goal = EFFECT_WORDS[meaning.effect]
            if p >= 0.3:
                also = [f"{b2} ({percent(p2)})" for p2, b2 in ranked[1:3] if p2 >= 0.2]
                more = f"; {', '.join(also)} might too" if also else ""
                return f"To make object {seen.id} {goal}, {b} it ({percent(p)}){more}."
            planned = self._plan_effect(seen, meaning.effect)
            if planned:
                return (
                    f"No single behavior makes object {seen.id} {goal} (best: {b}, "
                    f"{percent(p)}), but in steps: {planned}."
                )
            return f"Nothing I can do makes object {seen.id} {goal} (best: {b}, {percent(p)})."
        if kind == "act":
            return self.act(seen, meaning.behavior)
        if kind == "move":
            return self.move(seen, meaning.directions)
        raise Refusal(f"I cannot answer a {kind} yet.")

    @staticmethod
    def _behaviors(word: str) -> list[str]:
        if word == "push":
            return ["push-left", "push-right", "push-forward"]
        if word == "grasp":
            return ["top-grasp", "side-grasp"]
        return [word]

    def _plan_effect(self, seen: Seen, effect: str) -> str:
        try:
            reply = self.planner.plan(object=seen.id, goal=Goal(kind="effect", effect=effect))
        except RpcError:
            return ""
        if not reply.found:
            return ""
        return " then ".join(s.behavior for s in reply.steps)

    def act(self, seen: Seen, behavior: str) -> str:
        if behavior == "push":
            raise Clarify(f"Which way shall I push object {seen.id}: left, right or forward?")
        if behavior == "grasp":
            per = self.effects(seen)
            column = EFFECTS.index("grasped")
            behavior = max(("top-grasp", "side-grasp"), key=lambda b: per[b][column])
        if behavior not in BEHAVIORS:
            raise Refusal(f"I cannot {behavior}.")
        result = self.sim.act(behavior=behavior, object=seen.id, timeout=120)
        self.sim.settle(max_time=2.0)
        return f"I did {behavior} on object {seen.id}: {PAST[result.effect]}."

    def move(self, seen: Seen, directions: tuple[str, ...]) -> str:
        lines = []
        for direction in directions:
            dx, dy = OFFSETS[direction]
            goal = Goal(kind="offset", dx=dx, dy=dy, tolerance=0.06)
            try:
                reply = self.planner.execute(object=seen.id, goal=goal, timeout=600)
            except RpcError as exc:
                lines.append(f"I could not move object {seen.id} {direction}: {exc.message}")
                break
            steps = " then ".join(s.behavior for s in reply.steps) or "nothing"
            if reply.success:
                lines.append(f"moved object {seen.id} {direction} ({steps})")
            else:
                lines.append(
                    f"tried to move object {seen.id} {direction} ({steps}) but {reply.reason}"
                )
                break
        return "I " + "; then I ".join(lines) + "."

    # --- the port -----------------------------------------------------------------------

    def handle_ask(self, req: msg.Ask) -> msg.AskReply:
        try:
            meanings = grammar.parse(req.text)
        except grammar.UnknownWords as exc:
            known = grammar.vocabulary()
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
        scene = self.scene()
        answers, clauses, status = [], [], "ok"
        for meaning in meanings:
            try:
                text = self.answer(meaning, scene)
                clause_status = "ok"
            except Clarify as exc:
                text, clause_status = str(exc), "ambiguous"
            except Refusal as exc:
                text, clause_status = str(exc), "refused"
            answers.append(text)
            clauses.append(
                msg.Clause(
                    kind=meaning.kind,
                    status=clause_status,
                    meaning=_meaning_map(meaning),
                    answer=text,
                )
            )
            if clause_status != "ok":
                status = clause_status
                break  # later clauses may depend on this one ("then push it")
            if meaning.kind in ("act", "move"):
                scene = self.scene()  # the table changed
        return msg.AskReply(answer=" ".join(answers), status=status, clauses=clauses)


def _meaning_map(meaning: grammar.Meaning) -> dict:
    out = {k: v for k, v in dataclasses.asdict(meaning).items() if v not in ("", (), None)}
    if meaning.ref is not None:
        out["ref"] = meaning.ref.words()
    if "directions" in out:
        out["directions"] = list(out["directions"])
    return out
