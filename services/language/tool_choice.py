"""Which object to push with (bus-free, thesis 5.1): the ``which_tool`` clause ("what could I use
to push the far box?", "which object should I push the cup left with?"), answered from the
affordance predictions alone: for the object meant, each push the verb names by the hand and
with every other object on the table that perception sees as one a hand could hold by one end
(``core.tool_relations.holdable``; for a pull, as a hook: ``hooked``), the likeliest way to
make it move as the push is for (``TOOL_MOVES``), with the probability the predictors give,
and the hand's beside it: why that tool, in the robot's own numbers, never a guess.
"""

from __future__ import annotations

from bus_schema.sim import EFFECTS
from core.tool_relations import PULL, can_do
from services.language.actions import AIM, TOOL_MOVES, hand_behaviors, tool_behaviors
from services.language.meaning import Meaning
from services.language.terms import EFFECT_WORDS, Refusal, Seen, asking_within, percent

LIKELY = 0.5  # below this for every choice, the answer says nothing here makes it likely


def _best(per: dict, behaviors: list[str], aims: dict[str, str]) -> tuple[float, str]:
    """(probability, behavior) of the behavior likeliest to cause what it is for."""
    return max((float(per[b][EFFECTS.index(aims[b])]), b) for b in behaviors)


def _with(per: dict, verb: str) -> tuple[float, str]:
    """The best of the tool behaviors ``verb`` names that the tool predictions ``per`` have
    (Refusal when none is learned)."""
    return _best(per, tool_behaviors(verb, per), TOOL_MOVES)


def answer(answerer, meaning: Meaning, scene: list[Seen]) -> str:
    """The ``which_tool`` answer (module docstring); the object meant becomes "it"."""
    with asking_within("ref"):
        seen = answerer.resolve(meaning.ref, scene)
    pushes = tool_behaviors(meaning.behavior)  # a grasp: refused, saying why
    hand_p, hand_b = _best(answerer.effects(seen), hand_behaviors(meaning.behavior), AIM)
    hand = f"by hand: {percent(hand_p)} that {hand_b} makes it {EFFECT_WORDS[AIM[hand_b]]}"
    pull = pushes == [PULL]
    tools = [  # what looks fit for it: a hook pulls, a stick pushes
        s for s in scene
        if s.id != seen.id and s.features is not None and can_do(s.features, pushes[0])
    ]  # fmt: skip
    if not tools:
        what = "a hook" if pull else (
            "a box or a cylinder thin enough to hold and at least twice as long"
        )  # fmt: skip
        raise Refusal(
            f"I see nothing on the table I could {'pull' if pull else 'push'} object "
            f"{seen.id} with ({what}); {hand}."
        )
    ranked = sorted(
        ((*_with(answerer.tool_effects(seen, t), meaning.behavior), t) for t in tools),
        key=lambda r: (-r[0], r[2].id),
    )
    p, behavior, tool = ranked[0]
    others = "; ".join(f"object {t.id} {percent(q)}" for q, _, t in ranked[1:3])
    rest = f" (the others: {others})" if others else ""
    with_it = (
        f"{percent(p)} that {behavior} with it makes object {seen.id} "
        f"{EFFECT_WORDS[TOOL_MOVES[behavior]]}{rest}"
    )
    if max(p, hand_p) < LIKELY:
        return f"Nothing here makes that likely: the best tool is {tool.description()}, " + (
            f"{with_it}; {hand}."
        )
    if hand_p >= p:
        return f"My hand will do ({hand}); the best tool, {tool.description()}: {with_it}."
    return f"I would use {tool.description()}: {with_it}; {hand}."
