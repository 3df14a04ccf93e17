"""Answering a parsed question about the table (bus-free): resolve the object meant, then
say what it is, whether it has an adjective, what a behavior would do to it, what makes an
effect happen, or do it (a behavior, a move in steps).

What the robot knows and does comes through a small protocol (``Robot``: the affordance
predictions, a behavior done, a move planned and carried out, an effect planned); the
language service implements it over the bus, the unit tests over a fake table. The table
itself comes in as ``Seen`` objects (what perception sees, what the concept service calls
them).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Protocol

import numpy as np

from bus_schema.sim import BEHAVIORS, EFFECTS
from core.vocabulary import PAIR_OF, PAIRS
from services.language import grammar, odd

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


SURE = 0.3  # a behavior that gives an effect this often is the way to it, without a plan
TIE = 0.02  # two objects whose degrees of an adjective differ by less are asked about


def degree(seen: Seen, adjective: str) -> float:
    """How ``adjective`` the adjective model calls the object: its confidence when its
    label is that adjective, one minus it when the label is the pair's other word."""
    label, conf = seen.adjectives[PAIR_OF[adjective]]
    return conf if label == adjective else 1.0 - conf


def percent(p: float) -> str:
    return f"{100 * p:.0f} %"


class Robot(Protocol):
    def effects(self, features: np.ndarray) -> dict[str, np.ndarray]:
        """Per behavior, the probabilities of the 8 effects (``EFFECTS`` order)."""

    def do(self, behavior: str, object_id: int) -> str:
        """Run a behavior on the object and let it settle: the effect label."""

    def move(self, object_id: int, dx: float, dy: float) -> tuple[bool, list[str], str]:
        """Move the object by (dx, dy) m in steps: success, behaviors done, why not.
        Raises Refusal when it cannot even start."""

    def plan_effect(self, object_id: int, effect: str) -> list[str]:
        """Behaviors that bring ``effect`` about in steps; empty when none does."""

    def compare(self, a: np.ndarray, b: np.ndarray, adjective: str) -> dict[str, float]:
        """P(the object of features ``a`` is more ``adjective`` than that of ``b``) by each
        relative-adjective model (AS first). Raises Refusal when none was learned."""


class Answerer:
    """Answers meanings about a scene; remembers the object "it" refers to."""

    def __init__(self, robot: Robot):
        self.robot = robot
        self.it: int | None = None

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
        if ref.most:  # graded among the objects perception sees (the others have no degree)
            seen = [s for s in found if s.features is not None]
            if not seen:
                raise Refusal(f"I cannot see any {ref.noun or 'object'} from here.")
            return self._remember(self.most(ref.most, seen))
        if len(found) > 1:
            options = "; ".join(s.description() for s in found)
            raise Clarify(f"Which {ref.noun or 'one'} do you mean: {options}?")
        return self._remember(found[0])

    def most(self, adjective: str, candidates: list[Seen]) -> Seen:
        """The candidate the adjective models call most ``adjective``; a near tie (within
        ``TIE``) is asked back."""
        pair = PAIR_OF[adjective]
        if any(pair not in s.adjectives for s in candidates):
            raise Refusal(f"I have not learned {pair} yet.")
        ranked = sorted(candidates, key=lambda s: -degree(s, adjective))
        if len(ranked) > 1 and degree(ranked[0], adjective) - degree(ranked[1], adjective) < TIE:
            a, b = ranked[0], ranked[1]
            raise Clarify(
                f"Object {a.id} and object {b.id} look as {adjective} as each other to me "
                f"({percent(degree(a, adjective))}, {percent(degree(b, adjective))}): "
                "which do you mean?"
            )
        return ranked[0]

    def _remember(self, seen: Seen) -> Seen:
        self.it = seen.id
        return seen

    def _needs_features(self, seen: Seen) -> np.ndarray:
        if seen.features is None:
            raise Refusal(f"I cannot see object {seen.id} from here.")
        return seen.features

    def effects(self, seen: Seen) -> dict[str, np.ndarray]:
        return self.robot.effects(self._needs_features(seen))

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
        if kind == "which_most":
            candidates = [s for s in scene if not meaning.noun or s.noun[0] == meaning.noun]
            candidates = [s for s in candidates if s.features is not None]
            if not candidates:
                what = f"no {meaning.noun}" if meaning.noun else "nothing"
                raise Refusal(f"I see {what} on the table.")
            best = self._remember(self.most(meaning.adjective, candidates))
            others = ", ".join(
                f"object {s.id}: {percent(degree(s, meaning.adjective))}"
                for s in candidates
                if s is not best
            )
            word = grammar.SUPERLATIVE[meaning.adjective]
            return (
                f"{best.description()[0].upper()}{best.description()[1:]} is the {word} "
                f"({meaning.adjective} {percent(degree(best, meaning.adjective))}"
                f"{'; ' + others if others else ''})."
            )
        if kind == "odd_one_out":
            return self.odd_one_out(scene)
        if kind == "compare":
            return self.compare(meaning, scene)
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
            ranked = self.ranked(seen, meaning.effect)
            p, b = ranked[0]
            goal = EFFECT_WORDS[meaning.effect]
            if p >= SURE:
                also = [f"{b2} ({percent(p2)})" for p2, b2 in ranked[1:3] if p2 >= 0.2]
                more = f"; {', '.join(also)} might too" if also else ""
                return f"To make object {seen.id} {goal}, {b} it ({percent(p)}){more}."
            planned = " then ".join(self.robot.plan_effect(seen.id, meaning.effect))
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
        if kind == "effect":
            return self.bring_about(seen, meaning.effect)
        raise Refusal(f"I cannot answer a {kind} yet.")

    def compare(self, meaning: grammar.Meaning, scene: list[Seen]) -> str:
        """Is ``ref`` more ``adjective`` than ``other``, by the relative model (AS)."""
        before = self.it
        first = self.resolve(meaning.ref, scene)
        if meaning.other.it:  # "it" is the object named before this question
            self.it = before
        second = self.resolve(meaning.other, scene)
        self.it = first.id
        if first.id == second.id:
            raise Refusal(f"That is object {first.id} twice: compare two objects.")
        p = self.robot.compare(
            self._needs_features(first), self._needs_features(second), meaning.adjective
        )
        model = "AS" if "AS" in p else next(iter(p))
        more = p[model]
        word = grammar.COMPARATIVE[meaning.adjective]
        if more >= 0.5:
            return f"Yes: object {first.id} is {word} than object {second.id} ({percent(more)})."
        opposite = next(a for a in PAIR_OF[meaning.adjective].split("-") if a != meaning.adjective)
        return (
            f"No: object {first.id} is {grammar.COMPARATIVE[opposite]} than object "
            f"{second.id} ({percent(1.0 - more)})."
        )

    def attributes(self, seen: Seen) -> list[odd.Attribute]:
        """What the robot calls ``seen`` and expects of it (the odd-one-out game's terms)."""
        out = [odd.Attribute("noun", "noun", seen.noun[0])]
        out += [odd.Attribute(p, "adjective", seen.adjectives[p][0])
                for p in PAIRS if p in seen.adjectives]  # fmt: skip
        for behavior, p in self.effects(seen).items():
            out.append(odd.Attribute(behavior, "affordance", EFFECTS[int(np.argmax(p))]))
        return out

    def judge_odd(self, scene: list[Seen]) -> tuple[list[Seen], odd.Verdict]:
        """The objects of ``scene`` perception sees, and the odd-one-out verdict over them."""
        seen = [s for s in scene if s.features is not None]
        if len(seen) < 3:
            raise Refusal(
                f"The odd one out needs three objects or more on the table; I see {len(seen)}."
            )
        return seen, odd.odd_one_out([self.attributes(s) for s in seen])

    def odd_one_out(self, scene: list[Seen]) -> str:
        """Which object does not belong, and why: where the others agree."""
        seen, verdict = self.judge_odd(scene)
        return self.odd_text(seen, verdict)

    def odd_text(self, seen: list[Seen], verdict: odd.Verdict) -> str:
        if verdict.odd is None:
            top = max(verdict.scores)
            tied = [s.id for s, score in zip(seen, verdict.scores, strict=True) if score == top]
            if top == 0:
                return (
                    "None of them is the odd one out: no object differs where all the others agree."
                )
            names = ", ".join(f"object {i}" for i in tied[:-1]) + f" and object {tied[-1]}"
            return f"I cannot tell: {names} each stand out as much as the other."
        best = self._remember(seen[verdict.odd])
        reasons = verdict.reasons[verdict.odd][:3]
        words = {kind: [(a, shared) for a, shared in reasons if a.kind == kind]
                 for kind in odd.WEIGHTS}  # fmt: skip
        theirs, mine = [], []
        if words["noun"] or words["adjective"]:
            their = [shared for _, shared in words["adjective"]]
            its = [a.value for a, _ in words["adjective"]]
            for a, shared in words["noun"]:
                their.append(f"{shared}es" if shared == "box" else f"{shared}s")
                its.append(a.value)
            article = "an" if its[0][0] in "aeiou" else "a"
            theirs.append(f"are {' '.join(their)}")
            mine.append(
                f"is {article} {' '.join(its)}" if words["noun"] else f"is {' and '.join(its)}"
            )
        by_theirs: dict[str, list[str]] = {}  # their shared effect -> behaviors
        by_mine: dict[str, list[str]] = {}  # its effect -> behaviors
        for a, shared in words["affordance"]:
            by_theirs.setdefault(shared, []).append(a.key)
            by_mine.setdefault(a.value, []).append(a.key)
        for shared, keys in by_theirs.items():
            theirs.append(f"would {EFFECT_WORDS[shared]} if I {' or '.join(keys)} them")
        for value, keys in by_mine.items():
            mine.append(f"would {EFFECT_WORDS[value]} if I {' or '.join(keys)} it")
        return (
            f"{best.description()[0].upper()}{best.description()[1:]} is the odd one out: "
            f"the others {' and '.join(theirs)}; it {' and '.join(mine)}."
        )

    @staticmethod
    def _behaviors(word: str) -> list[str]:
        if word == "push":
            return ["push-left", "push-right", "push-forward"]
        if word == "grasp":
            return ["top-grasp", "side-grasp"]
        return [word]

    def act(self, seen: Seen, behavior: str) -> str:
        if behavior == "push":
            raise Clarify(f"Which way shall I push object {seen.id}: left, right or forward?")
        if behavior == "grasp":
            per = self.effects(seen)
            column = EFFECTS.index("grasped")
            behavior = max(("top-grasp", "side-grasp"), key=lambda b: per[b][column])
        if behavior not in BEHAVIORS:
            raise Refusal(f"I cannot {behavior}.")
        effect = self.robot.do(behavior, seen.id)
        return f"I did {behavior} on object {seen.id}: {PAST[effect]}."

    def ranked(self, seen: Seen, effect: str) -> list[tuple[float, str]]:
        """(probability of ``effect``, behavior) for every behavior, likeliest first."""
        column = EFFECTS.index(effect)
        per = self.effects(seen)
        return sorted(((float(p[column]), b) for b, p in per.items()), reverse=True)

    def bring_about(self, seen: Seen, effect: str) -> str:
        """Do what most likely makes ``effect`` happen to the object: the best behavior when
        one gives it with at least ``SURE``, else the planner's steps; stop when it happened."""
        p, best = self.ranked(seen, effect)[0]
        goal = EFFECT_WORDS[effect]
        steps = [best] if p >= SURE else self.robot.plan_effect(seen.id, effect)
        if not steps:
            return f"Nothing I can do makes object {seen.id} {goal} (best: {best}, {percent(p)})."
        done = []
        for behavior in steps:
            happened = self.robot.do(behavior, seen.id)
            done.append(f"{behavior} ({PAST[happened]})")
            if happened == effect:
                return f"I did {' then '.join(done)} on object {seen.id}: done."
        return f"I did {' then '.join(done)} on object {seen.id}, but it did not {goal}."

    def move(self, seen: Seen, directions: tuple[str, ...]) -> str:
        lines = []
        for direction in directions:
            dx, dy = OFFSETS[direction]
            try:
                success, behaviors, why = self.robot.move(seen.id, dx, dy)
            except Refusal as exc:
                lines.append(f"could not move object {seen.id} {direction}: {exc}")
                break
            steps = " then ".join(behaviors) or "nothing"
            if success:
                lines.append(f"moved object {seen.id} {direction} ({steps})")
            else:
                lines.append(f"tried to move object {seen.id} {direction} ({steps}) but {why}")
                break
        return "I " + "; then I ".join(lines) + "."

    def ask(
        self, meanings: list[grammar.Meaning], scene: Callable[[], list[Seen]]
    ) -> tuple[str, str, list[tuple[grammar.Meaning, str, str]]]:
        """Answer each clause in turn over the table ``scene()`` returns (looked at again
        after an act or a move); stops at the first clause that is refused or needs an
        answer first. Returns the answer, its status and (meaning, status, text) per clause."""
        try:
            table = scene()
        except Refusal as exc:  # the table cannot be seen or named (nothing learned yet)
            return str(exc), "refused", []
        answers, clauses, status = [], [], "ok"
        for meaning in meanings:
            try:
                text, clause_status = self.answer(meaning, table), "ok"
            except Clarify as exc:
                text, clause_status = str(exc), "ambiguous"
            except Refusal as exc:
                text, clause_status = str(exc), "refused"
            answers.append(text)
            clauses.append((meaning, clause_status, text))
            if clause_status != "ok":
                status = clause_status
                break  # later clauses may depend on this one ("then push it")
            if meaning.kind in ("act", "move", "effect"):
                try:
                    table = scene()  # the table changed
                except Refusal as exc:
                    answers.append(str(exc))
                    status = "refused"
                    break
        return " ".join(answers), status, clauses


def meaning_map(meaning: grammar.Meaning) -> dict:
    out = {k: v for k, v in dataclasses.asdict(meaning).items() if v not in ("", (), None)}
    if meaning.ref is not None:
        out["ref"] = meaning.ref.words()
    if meaning.other is not None:
        out["other"] = meaning.other.words()
    if "directions" in out:
        out["directions"] = list(out["directions"])
    return out
