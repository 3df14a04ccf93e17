"""What the robot can do with the objects in view (bus-free): the ``can_do`` clause ("which
objects can you knock over?", "can you grasp the ball?", "what can you do with the cup?"),
answered from the affordance predictions with their probabilities, never from a guess: an
object perception does not see is left out and said so.

A behavior "works" on an object when the effect it is for (``AIM``: a push left moves it
left, a pull brings it closer, a grasp grasps it), or the effect asked for, is the
likeliest effect the predictor gives.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from bus_schema.sim import EFFECTS
from services.language.actions import AIM, hand_behaviors
from services.language.meaning import Meaning
from services.language.terms import EFFECT_WORDS, Refusal, Seen, doing, percent

WHAT_I_DO = (
    "I can push an object left, right or forward, pull it closer, and grasp it from the top "
    "or the side; ask me what each would do to an object ('what can you do with object 1?')."
)
Effects = Callable[[Seen], dict[str, np.ndarray]]


def _said(behavior: str) -> str:
    if behavior.endswith("-grasp"):
        return f"grasp from the {behavior.split('-')[0]}"
    return behavior.replace("-", " ")


def _outcome(p: np.ndarray) -> tuple[str, float]:
    best = int(np.argmax(p))
    return EFFECTS[best], float(p[best])


def expected(per: dict[str, np.ndarray], name: Callable[[str], str] = _said) -> list[str]:
    """Each behavior's likeliest effect with its probability, "push left: move left (92 %)"
    (``name``: how a behavior is said)."""
    out = []
    for b, p in per.items():
        effect, likeliest = _outcome(p)
        out.append(f"{name(b)}: {EFFECT_WORDS[effect]} ({percent(likeliest)})")
    return out


def one(meaning: Meaning, seen: Seen, effects: Effects) -> str:
    """Whether each behavior named would do what it is for (or the effect asked) to one
    object; no behavior named: what each would do."""
    per = effects(seen)
    if not meaning.behavior and not meaning.effect:
        return f"With object {seen.id} I expect: {'; '.join(expected(per))}."
    lines = []
    for b in hand_behaviors(meaning.behavior):
        target = meaning.effect or AIM[b]
        likeliest, p = _outcome(per[b])
        wanted = float(per[b][EFFECTS.index(target)])
        if likeliest == target:
            lines.append(f"yes: if I {doing(b, f'object {seen.id}')}, it will most likely "
                         f"{EFFECT_WORDS[target]} ({percent(wanted)})")  # fmt: skip
        else:
            lines.append(f"probably not: if I {doing(b, f'object {seen.id}')}, it will most likely "
                         f"{EFFECT_WORDS[likeliest]} ({percent(p)}; {EFFECT_WORDS[target]} "
                         f"{percent(wanted)})")  # fmt: skip
    text = "; ".join(lines)
    return text[0].upper() + text[1:] + "."


def over_table(meaning: Meaning, scene: list[Seen], effects: Effects) -> str:
    """The objects in view on which the behavior named (or any) would most likely give
    its effect (or the one asked); nothing named: what the robot can do at all."""
    if not meaning.behavior and not meaning.effect:
        return WHAT_I_DO
    hits, best, unseen = [], None, []
    for seen in scene:
        try:
            per = effects(seen)
        except Refusal:
            unseen.append(seen.id)
            continue
        for b in hand_behaviors(meaning.behavior):
            target = meaning.effect or AIM[b]
            wanted = float(per[b][EFFECTS.index(target)])
            if best is None or wanted > best[0]:
                best = (wanted, seen.id, b, target)
            if _outcome(per[b])[0] == target:
                hits.append((wanted, seen.id, b, target))
    if unseen:
        note = f" (I cannot see object{'s' if len(unseen) > 1 else ''} "
        note += f"{', '.join(str(i) for i in unseen)} clearly.)"
    else:
        note = ""
    if not hits:
        if best is None:
            return "I see no object clearly enough to say." + note
        p, oid, b, target = best
        would = f"would {EFFECT_WORDS[target]} if I {doing(b, 'it')} ({percent(p)})"
        best_one = f"the likeliest is object {oid}, which {would}"
        return f"None of them, as far as I can tell: {best_one}.{note}"
    kept: dict[int, tuple] = {}
    for hit in sorted(hits, reverse=True):
        kept.setdefault(hit[1], hit)
    listed = ", ".join(
        f"object {oid} ({_said(b)}: {EFFECT_WORDS[target]} {percent(p)})"
        for p, oid, b, target in kept.values()
    )
    return f"Most likely: {listed}.{note}"
