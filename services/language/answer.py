"""Answering a parsed question about the table (bus-free): resolve the object meant
(``resolve.Resolver``), then say what it is, whether it has an adjective, which is the
most so, whether one is more so than another, which is the odd one out, what a behavior
would do to it and how it would move it, what makes an effect happen; commands are done by
``actions.Actions``.

What the robot knows and does comes through a small protocol (``terms.Robot``: the
affordance predictions, a behavior done, a move planned and carried out, an effect
planned, a comparison); the language service implements it over the bus, the unit tests
over a fake table. The table itself comes in as ``Seen`` objects (what perception sees,
what the concept service calls them).
"""

from __future__ import annotations

from collections.abc import Callable

import msgspec
import numpy as np

from bus_schema.sim import EFFECTS
from core.vocabulary import PAIR_OF, PAIRS
from services.language import able, grammar, history, manner, odd, talk, tool_choice
from services.language.actions import Actions, hand_behaviors, tool_behaviors, tool_phrase
from services.language.lexicon import COMPARATIVE, SUPERLATIVE
from services.language.meaning import replaced_at
from services.language.resolve import Resolver
from services.language.terms import (
    EFFECT_WORDS,
    SURE,
    Clarify,
    Refusal,
    Seen,
    asking_within,
    degree,
    percent,
)

#: said after words from an object's last views (``Seen.stale``)
STALE = (
    " I cannot see it clearly now (it touches another object or is hidden): that is how it "
    "looked when I last did."
)


class Answerer(Actions, Resolver):
    """Answers meanings about a scene (its references resolved by ``Resolver``, which
    remembers the object "it" refers to; its commands done by ``Actions``)."""

    # --- answers ------------------------------------------------------------------------

    def answer(self, meaning: grammar.Meaning, scene: list[Seen]) -> str:
        """The answer to one clause: by its kind, a method of the table (``SCENE_ANSWERS``
        over the whole table, ``OBJECT_ANSWERS`` over the object ``ref`` names)."""
        over_table = SCENE_ANSWERS.get(meaning.kind)
        if over_table is not None:
            return over_table(self, meaning, scene)
        over_object = OBJECT_ANSWERS.get(meaning.kind)
        if over_object is None:
            raise Refusal(f"I cannot answer a {meaning.kind} yet.")
        with asking_within("ref"):
            seen = self.resolve(meaning.ref, scene)
        tool = self._instrument(meaning, seen, scene)
        return over_object(self, meaning, seen, tool)

    def _which(self, meaning: grammar.Meaning, scene: list[Seen]) -> str:
        """ "which objects are <adjective> / which are <nouns>"."""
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
        listed = ", ".join(f"object {s.id} ({percent(c)})" for s, c in zip(hits, conf, strict=True))
        return f"{'These are' if len(hits) > 1 else 'This is'} {word}: {listed}."

    def _which_most(self, meaning: grammar.Meaning, scene: list[Seen]) -> str:
        """ "which is the tallest (box)": the winner becomes "it"."""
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
        word = SUPERLATIVE[meaning.adjective]
        return (
            f"{best.sentence_start()} is the {word} "
            f"({meaning.adjective} {percent(degree(best, meaning.adjective))}"
            f"{'; ' + others if others else ''})."
        )

    def _describe(self, meaning: grammar.Meaning, scene: list[Seen]) -> str:
        """An object in general: its words, then what each behavior would most likely do
        to it (the affordance predictions); ``ref.all``: every object seen, by its words."""
        if meaning.ref is None or meaning.ref.all:
            if not scene:
                return "I see nothing on the table."
            said = ", ".join(s.description() for s in scene)
            return f"I see {len(scene)} object{'s' if len(scene) > 1 else ''}: {said}."
        seen = self.resolve(meaning.ref, scene)
        text = self.what_is(seen)
        try:
            per = self.effects(seen)
        except Refusal as exc:  # no prediction without a clear view: the words alone
            return f"{text} {exc}"
        expect = able.expected(per, name=lambda b: b.replace("-", " "))
        return f"{text} What I expect each behavior to do to it: {'; '.join(expect)}."

    def _clarified(self, meanings: list[grammar.Meaning]) -> list[grammar.Meaning]:
        """A reply naming one object ("the cup") after a question back: the clauses that
        waited on it, with that object; any other sentence drops them."""
        pending, self.pending = self.pending, []
        if pending and meanings and meanings[0].kind == "clarify":
            first = replaced_at(pending[0], self.pending_path or ("ref",), meanings[0].ref)
            return [first, *pending[1:], *meanings[1:]]
        return meanings

    def again(self, meaning: grammar.Meaning) -> grammar.Meaning:
        """The last clause answered, once more: ``times`` times (an act's, or a move's
        directions repeated), about ``ref`` when one is said ("what about the cup?")."""
        last = self.last
        if last is None:
            raise Refusal("I have not done or been asked anything yet: what shall I do?")
        changes: dict = {}
        if meaning.ref is not None:
            if last.kind in SCENE_ANSWERS and last.kind not in ("describe", "can_do", "history"):
                raise Refusal(f"'{last.kind.replace('_', ' ')}' is about the whole table: "
                              "ask it of that object in words")  # fmt: skip
            changes["ref"] = meaning.ref
        if last.kind == "act":
            changes["times"] = meaning.times
        elif last.kind == "move" and meaning.times > 1:
            changes["directions"] = last.directions * meaning.times
            changes["amounts"] = last.amounts * meaning.times
        return msgspec.structs.replace(last, **changes)

    def _can_do(self, meaning: grammar.Meaning, scene: list[Seen]) -> str:
        """What a behavior would do (``able``): to the object named, or to each in view."""
        if meaning.ref is None:
            return able.over_table(meaning, scene, self.effects)
        return able.one(meaning, self.resolve(meaning.ref, scene), self.effects)

    def _odd_one_out(self, meaning: grammar.Meaning, scene: list[Seen]) -> str:
        return self.odd_one_out(scene)

    def _what_is(self, meaning: grammar.Meaning, seen: Seen, tool: Seen | None) -> str:
        return self.what_is(seen)

    def _is_adj(self, meaning: grammar.Meaning, seen: Seen, tool: Seen | None) -> str:
        self._needs_words(seen)
        if meaning.noun and not meaning.adjective:  # "is object 1 a ball?"
            return seen.is_noun(meaning.noun) + (STALE if seen.stale else "")
        pair = PAIR_OF[meaning.adjective]
        if pair not in seen.adjectives:
            raise Refusal(f"I have not learned {pair} yet.")
        label, conf = seen.adjectives[pair]
        yes = label == meaning.adjective
        text = f"{'Yes' if yes else 'No'}: object {seen.id} is {label} ({percent(conf)})."
        return text + (STALE if seen.stale else "")

    def _what_happens(self, meaning: grammar.Meaning, seen: Seen, tool: Seen | None) -> str:
        """What each behavior meant (by the hand, or pushing with ``tool``) would do."""
        if tool is not None:
            per = self.tool_effects(seen, tool)
            lines = [
                self._likely(f"if I {tool_phrase(b, seen.id, tool.id)}", per[b])
                for b in tool_behaviors(meaning.behavior, per)
            ]
        else:
            per = self.effects(seen)
            lines = [
                self._likely(f"if I {b} object {seen.id}", per[b])
                for b in hand_behaviors(meaning.behavior)
            ]
        text = "; ".join(lines)
        return text[0].upper() + text[1:] + "."

    def _how_moves(self, meaning: grammar.Meaning, seen: Seen, tool: Seen | None) -> str:
        per, features = self.effects(seen), self._needs_features(seen)
        lines = [
            manner.how_text(seen.id, b, per[b], lambda b: self.robot.adverbs(features, b))
            for b in hand_behaviors(meaning.behavior)
        ]
        return " ".join(lines)

    def _what_can(self, meaning: grammar.Meaning, seen: Seen, tool: Seen | None) -> str:
        """The behavior most likely to bring ``effect`` about, else a plan of steps."""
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

    def _act(self, meaning: grammar.Meaning, seen: Seen, tool: Seen | None) -> str:
        """The behavior, ``times`` times: each after the one before has ended."""
        said = []
        for _ in range(meaning.times):
            if tool is not None:
                said.append(self.act_with(seen, meaning.behavior, tool))
            else:
                said.append(self.act(seen, meaning.behavior))
        return " ".join(said[:1] + [f"Again: {s.split(': ', 1)[-1]}" for s in said[1:]])

    def _move(self, meaning: grammar.Meaning, seen: Seen, tool: Seen | None) -> str:
        return self.move(seen, meaning.directions, tool, meaning.amounts)

    def _effect(self, meaning: grammar.Meaning, seen: Seen, tool: Seen | None) -> str:
        return self.bring_about(seen, meaning.effect)

    def what_is(self, seen: Seen) -> str:
        """Its noun and adjectives with their probabilities, hedged by ``terms.certainty``;
        an object not seen clearly now is described as it was last seen, and says so."""
        self._needs_words(seen)
        noun = f"{seen.noun[0]} {percent(seen.noun[1])}"
        if seen.noun_certainty() == "unsure":
            noun += f", {seen.noun_alt[0]} {percent(seen.noun_alt[1])}: I cannot tell which"
        parts, unsure = [noun], []
        for pair in PAIRS:
            if pair not in seen.adjectives:
                continue
            label, p = seen.adjectives[pair]
            if seen.adjective_certainty(pair) == "unsure":
                unsure.append(f"{pair.replace('-', ' or ')}: I cannot tell ({label} {percent(p)})")
            else:
                parts.append(f"{label} {percent(p)}")
        words = seen.description()[len(f"object {seen.id} (") : -1]
        text = f"Object {seen.id} is {words} ({'; '.join([', '.join(parts), *unsure])})."
        return text + (STALE if seen.stale else "")

    @staticmethod
    def _likely(condition: str, p: np.ndarray) -> str:
        """ "<condition>, it will most likely <effect> (p)", with the second effect when it
        has at least 10 %."""
        order = np.argsort(p)[::-1]
        first, second = order[0], order[1]
        text = (
            f"{condition}, it will most likely {EFFECT_WORDS[EFFECTS[first]]} ({percent(p[first])})"
        )
        if p[second] >= 0.1:
            text += f", or {EFFECT_WORDS[EFFECTS[second]]} ({percent(p[second])})"
        return text

    def compare(self, meaning: grammar.Meaning, scene: list[Seen]) -> str:
        """Is ``ref`` more ``adjective`` than ``other``, by the relative model (AS)."""
        before = self.it
        with asking_within("ref"):
            first = self.resolve(meaning.ref, scene)
        if meaning.other.it:  # "it" is the object named before this question
            self.it = before
        with asking_within("other"):
            second = self.resolve(meaning.other, scene)
        self.it = first.id
        if first.id == second.id:
            raise Refusal(f"That is object {first.id} twice: compare two objects.")
        p = self.robot.compare(
            self._needs_features(first), self._needs_features(second), meaning.adjective
        )
        model = "AS" if "AS" in p else next(iter(p))
        more = p[model]
        word = COMPARATIVE[meaning.adjective]
        if more >= 0.5:
            return f"Yes: object {first.id} is {word} than object {second.id} ({percent(more)})."
        opposite = next(a for a in PAIR_OF[meaning.adjective].split("-") if a != meaning.adjective)
        return (
            f"No: object {first.id} is {COMPARATIVE[opposite]} than object "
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
        """The verdict in words; the odd object becomes "it"."""
        if verdict.odd is None:
            return odd.no_single_one([s.id for s in seen], verdict.scores)
        best = self._remember(seen[verdict.odd])
        return odd.explain(best.sentence_start(), verdict.reasons[verdict.odd], EFFECT_WORDS)

    def ask(
        self, meanings: list[grammar.Meaning], scene: Callable[[], list[Seen]], said: str = ""
    ) -> tuple[str, str, list[tuple[grammar.Meaning, str, str]]]:
        """Answer each clause in turn over the table ``scene()`` returns (looked at again
        after an act or a move; not at all when no clause needs it: ``looks``);
        stops at the first clause that is refused or needs an answer first. ``said``: the
        sentence as read. Returns the answer, its status and (meaning, status, text) per
        clause."""
        meanings = self._clarified(meanings)
        self.said = said
        table: list[Seen] = []
        if any(looks(m) for m in meanings):
            try:
                table = scene()
            except Refusal as exc:  # the table cannot be seen or named (nothing learned yet)
                return str(exc), "refused", []
        answers, clauses, status = [], [], "ok"
        for k, said_meaning in enumerate(meanings):
            meaning = said_meaning
            try:
                if meaning.kind == "again":
                    meaning = self.again(meaning)
                if meaning.kind == "clarify":  # no question of mine before it
                    what = grammar.ref_words(meaning.ref)
                    raise Refusal(f"I did not ask which one: what shall I do with {what}?")
                if meaning.kind in talk.KINDS:
                    text, clause_status = talk.answer(meaning, said), "ok"
                else:
                    text, clause_status = self.answer(meaning, table), "ok"
            except Clarify as exc:
                text, clause_status = str(exc), "ambiguous"
                self.pending = [meaning, *meanings[k + 1 :]]  # what a reply naming one ends
                self.pending_path = exc.path  # where in it the one asked about sits
            except Refusal as exc:
                text, clause_status = str(exc), "refused"
            answers.append(text)
            clauses.append((said_meaning, clause_status, text))
            if clause_status != "ok":
                status = clause_status
                break  # later clauses may depend on this one ("then push it")
            if meaning.kind not in talk.KINDS:
                self.last = meaning  # what "do that again" repeats
            if meaning.kind in ("act", "move", "effect", "undo"):
                try:
                    table = scene()  # the table changed
                except Refusal as exc:
                    answers.append(str(exc))
                    status = "refused"
                    break
        return " ".join(answers), status, clauses


def looks(meaning: grammar.Meaning) -> bool:
    """Whether answering the clause looks at the table (talk and the record alone do not)."""
    if meaning.kind in history.KINDS:
        return history.needs_table(meaning)
    return meaning.kind not in talk.KINDS


#: the answers over the whole table, by the meaning's kind
SCENE_ANSWERS: dict[str, Callable[[Answerer, grammar.Meaning, list[Seen]], str]] = {
    "which": Answerer._which,
    "which_most": Answerer._which_most,
    "odd_one_out": Answerer._odd_one_out,
    "compare": Answerer.compare,
    "describe": Answerer._describe,
    "can_do": Answerer._can_do,
    "which_tool": tool_choice.answer,
    **dict.fromkeys(history.KINDS, history.answer),
}
#: the answers about one object (and the one it is pushed with), by the meaning's kind
OBJECT_ANSWERS: dict[str, Callable[[Answerer, grammar.Meaning, Seen, Seen | None], str]] = {
    "what_is": Answerer._what_is,
    "is_adj": Answerer._is_adj,
    "what_happens": Answerer._what_happens,
    "how_moves": Answerer._how_moves,
    "what_can": Answerer._what_can,
    "act": Answerer._act,
    "move": Answerer._move,
    "effect": Answerer._effect,
}
