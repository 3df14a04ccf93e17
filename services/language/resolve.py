"""Which object a clause means (bus-free): by number, by "it" (the one last talked about),
or by description, the most so of those described, and the one pushed with; and what the
robot expects of an object (its affordance predictions), which needs it seen now."""

from __future__ import annotations

import numpy as np

from core.tool_relations import hooked
from core.vocabulary import PAIR_OF
from services.language import grammar, history, places
from services.language.terms import (
    TIE,
    Clarify,
    Refusal,
    Robot,
    Seen,
    asking_within,
    degree,
    percent,
)


class Resolver:
    """Resolves references over a scene; remembers the object "it" refers to."""

    def __init__(self, robot: Robot):
        self.robot = robot
        self.it: int | None = None
        self.last: grammar.Meaning | None = None  # the last clause answered (``again``)
        self.pending: list[grammar.Meaning] = []  # the clauses a question back left waiting
        self.pending_path: tuple[str, ...] = ()  # where the one asked about sits (Clarify)
        self.deeds: list[history.Deed] = []  # what it did when told, oldest first
        self.said = ""  # the sentence being answered, as read (what a deed was asked by)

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
        if ref.shape:  # "the hook": what perception sees as one (no learned noun)
            found = [s for s in found if s.features is not None and hooked(s.features)]
        found = [s for s in found if all(s.has(a) for a in ref.adjectives)]
        if not found:
            seen = "; ".join(s.description() for s in scene) or "nothing"
            raise Refusal(
                f"I see no {' '.join([*ref.adjectives, ref.noun or ref.shape or 'one'])}. "
                f"I see: {seen}."
            )
        if places.placed(ref):  # where perception sees it: "the left one", "next to the box"
            if ref.most:
                raise Refusal("Say where it is or which is the most so, not both at once.")
            return self._remember(places.pick(ref, found, lambda r: self.resolve(r, scene)))
        if ref.most:  # graded among the objects perception sees (the others have no degree)
            seen = [s for s in found if s.features is not None]
            if not seen:
                raise Refusal(f"I cannot see any {ref.noun or 'object'} from here.")
            return self._remember(self.most(ref.most, seen))
        if len(found) > 1:
            options = "; ".join(s.description() for s in found)
            raise Clarify(f"Which {ref.noun or ref.shape or 'one'} do you mean: {options}?")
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

    @staticmethod
    def _needs_words(seen: Seen) -> None:
        """Words need a view now or the views of before (``stale``: said so)."""
        if seen.features is None and not seen.stale:
            raise Refusal(f"I cannot see object {seen.id} from here.")

    def _needs_features(self, seen: Seen) -> np.ndarray:
        if seen.features is None:
            raise Refusal(f"I cannot see object {seen.id} from here.")
        return seen.features

    def effects(self, seen: Seen) -> dict[str, np.ndarray]:
        return self.robot.effects(self._needs_features(seen))

    def tool_effects(self, seen: Seen, tool: Seen) -> dict[str, np.ndarray]:
        return self.robot.tool_effects(self._needs_features(seen), self._needs_features(tool))

    def _instrument(self, meaning: grammar.Meaning, seen: Seen, scene: list[Seen]) -> Seen | None:
        """The object a clause pushes with (None: the hand); "it" stays the one pushed."""
        if meaning.tool is None:
            return None
        with asking_within("tool"):
            tool = self.resolve(meaning.tool, scene)
        self._remember(seen)
        if tool.id == seen.id:
            raise Refusal(f"I cannot push object {seen.id} with itself.")
        self._needs_features(tool)  # a tool the robot does not see, it does not take
        return tool
