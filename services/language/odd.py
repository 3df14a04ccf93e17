"""The odd-one-out game (thesis 5.1): which of the objects on the table does not belong.

Each object is described by what the robot has learned to call it and to expect of it:
its noun, its adjective of each pair, and for each behavior the effect its affordance
predictor finds most likely. An object *stands out* on an attribute when every other object
agrees on that attribute and it does not. Its score is the weighted count of the attributes
it stands out on: a noun counts ``WEIGHTS["noun"]`` (a different kind of thing), an
adjective ``WEIGHTS["adjective"]``, a behavior's expected effect
``WEIGHTS["affordance"]`` (six behaviors, often saying the same thing twice: a ball that
rolls left and rolls right). The weights were fixed before the benchmark
(``benchmarks/bench_odd_one_out.py``) was first run.

The odd one out is the object of the highest score when it is the only one with it and
the score is above 0; otherwise there is none to name (a tie, or objects all alike or all
different). ``explain`` and ``no_single_one`` put the verdict in words.
"""

from __future__ import annotations

import dataclasses

WEIGHTS = {"noun": 2.0, "adjective": 1.0, "affordance": 0.5}


@dataclasses.dataclass(frozen=True)
class Attribute:
    """One attribute of an object: ``key`` (noun, an adjective pair, a behavior), its kind
    (a key of ``WEIGHTS``) and its value (a noun, an adjective, an effect)."""

    key: str
    kind: str
    value: str


@dataclasses.dataclass
class Verdict:
    """``odd``: the index of the odd object (None: no single one); ``scores`` per object;
    ``reasons`` per object: the attributes it stands out on, with the others' shared value."""

    odd: int | None
    scores: list[float]
    reasons: list[list[tuple[Attribute, str]]]


def odd_one_out(objects: list[list[Attribute]]) -> Verdict:
    """The verdict over ``objects`` (each a list of attributes; 3 or more objects)."""
    if len(objects) < 3:
        raise ValueError(f"the odd one out needs 3 objects or more, got {len(objects)}")
    values = [{a.key: a for a in attrs} for attrs in objects]
    scores, reasons = [], []
    for i, mine in enumerate(values):
        score, why = 0.0, []
        for key, attribute in mine.items():
            others = {v[key].value for j, v in enumerate(values) if j != i and key in v}
            if len(others) == 1 and all(key in v for v in values) and attribute.value not in others:
                score += WEIGHTS[attribute.kind]
                why.append((attribute, next(iter(others))))
        why.sort(key=lambda item: -WEIGHTS[item[0].kind])
        scores.append(score)
        reasons.append(why)
    top = max(scores)
    winners = [i for i, s in enumerate(scores) if s == top]
    odd = winners[0] if top > 0 and len(winners) == 1 else None
    return Verdict(odd, scores, reasons)


def no_single_one(ids: list[int], scores: list[float]) -> str:
    """Why no object is named: nothing stands out, or several stand out as much."""
    top = max(scores)
    if top == 0:
        return "None of them is the odd one out: no object differs where all the others agree."
    tied = [i for i, score in zip(ids, scores, strict=True) if score == top]
    names = ", ".join(f"object {i}" for i in tied[:-1]) + f" and object {tied[-1]}"
    return f"I cannot tell: {names} each stand out as much as the other."


def explain(subject: str, reasons: list[tuple[Attribute, str]], effect_words: dict) -> str:
    """ "<subject> is the odd one out: the others ...; it ...", from its first three
    standouts (the noun and adjectives as words, the behaviors' effects in
    ``effect_words``)."""
    words = {kind: [(a, shared) for a, shared in reasons[:3] if a.kind == kind]
             for kind in WEIGHTS}  # fmt: skip
    theirs, mine = [], []
    if words["noun"] or words["adjective"]:
        their = [shared for _, shared in words["adjective"]]
        its = [a.value for a, _ in words["adjective"]]
        for a, shared in words["noun"]:
            their.append(f"{shared}es" if shared == "box" else f"{shared}s")
            its.append(a.value)
        article = "an" if its[0][0] in "aeiou" else "a"
        theirs.append(f"are {' '.join(their)}")
        mine.append(f"is {article} {' '.join(its)}" if words["noun"] else f"is {' and '.join(its)}")
    by_theirs: dict[str, list[str]] = {}  # their shared effect -> behaviors
    by_mine: dict[str, list[str]] = {}  # its effect -> behaviors
    for a, shared in words["affordance"]:
        by_theirs.setdefault(shared, []).append(a.key)
        by_mine.setdefault(a.value, []).append(a.key)
    for shared, keys in by_theirs.items():
        theirs.append(f"would {effect_words[shared]} if I {' or '.join(keys)} them")
    for value, keys in by_mine.items():
        mine.append(f"would {effect_words[value]} if I {' or '.join(keys)} it")
    return (
        f"{subject} is the odd one out: the others {' and '.join(theirs)}; it {' and '.join(mine)}."
    )
