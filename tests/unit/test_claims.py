"""No answer states what the robot has not perceived, predicted or done (issue 43): every
sentence of the corpus, in order, to one answerer over a fake table and robot, and each
answer's claims checked against them: the objects it names are on the table, every
percentage is one of the probabilities the table's words or the robot's predictions
hold, every behavior it says it did (now or in its memory) was done on that object, every
move it says it made was asked of the planner, and the words it gives an object are that
object's."""

from __future__ import annotations

import re

import numpy as np
import pytest

from core.vocabulary import PAIRS
from services.language import corpus, grammar
from services.language.answer import Answerer, Seen
from tests.unit.language_fakes import FakeRobot

WORDS = {  # id -> noun, then (word, probability) for edgy-round, short-tall, thin-thick
    1: ("box", ("edgy", 0.9), ("short", 0.8), ("thick", 0.7)),
    2: ("cup", ("round", 0.6), ("tall", 0.95), ("thin", 0.85)),
    3: ("ball", ("round", 0.97), ("short", 0.9), ("thick", 0.75)),
    4: ("cylinder", ("round", 0.8), ("tall", 0.7), ("thin", 0.9)),
}
AT = {1: (-0.30, -0.15), 2: (-0.38, 0.0), 3: (-0.25, 0.15)}  # 4 is not seen now


class TalkingRobot(FakeRobot):
    """The fake robot, with a relative-adjective model and adverbs."""

    def compare(self, a, b, adjective):
        return {"AS": 0.8 if a[0] > b[0] else 0.3}

    def adverbs(self, features, behavior):
        return {"sliding-rolling": ("sliding", 0.65)}


def scene() -> list[Seen]:
    out = []
    for i, (noun, *words) in WORDS.items():
        seen = i in AT
        features = np.array([1.0 if i == 2 else 0.0]) if seen else None
        adjectives = dict(zip(PAIRS, words, strict=True))
        out.append(Seen(i, (0.0, 0.0), features, (noun, 0.85), adjectives, stale=not seen,
                        at=AT.get(i)))  # fmt: skip
    return out


def allowed_percents(robot: TalkingRobot, table: list[Seen]) -> set[int]:
    """Every probability the answers may quote, as a rounded percentage."""
    ps = [0.85, 0.8, 0.3, 0.2, 0.7, 0.65]  # nouns, the comparison both ways, the adverb
    for s in table:
        for _, p in s.adjectives.values():
            ps += [p, 1.0 - p]
        if s.features is not None:
            for row in robot.effects(s.features).values():
                ps += list(row)
            for other in table:
                if other.features is not None:
                    for row in robot.tool_effects(s.features, other.features).values():
                        ps += list(row)
    return {round(100 * p) for p in ps}


def claims_broken(answer: str, robot: TalkingRobot, table: list[Seen], allowed: set[int]):
    ids = {s.id for s in table}
    words = {s.id: {s.noun[0], *(w for w, _ in s.adjectives.values())} for s in table}
    # an object named, other than to say it is not there ("There is no object 9 ...")
    named = map(int, re.findall(r"(?<![Nn]o )[Oo]bject (\d+)", answer))
    broken = [f"object {n} is not on the table" for n in named if n not in ids]
    quoted = map(int, re.findall(r"(\d+) %", answer))
    broken += [f"{p} % is no probability the robot has" for p in quoted if p not in allowed]
    done = {(b, i) for b, i, *_ in robot.done}
    for steps, oid in re.findall(r"did ([a-z -]+?(?: \([^)]*\))?(?: then [a-z-]+(?: \([^)]*\))?)*)"
                                 r" on object (\d+)", answer):  # fmt: skip
        for step in re.sub(r" \([^)]*\)", "", steps).split(" then "):
            if (step.strip(), int(oid)) not in done:
                broken.append(f"it did not do {step} on object {oid}")
    moved = {m[0] for m in robot.moves}
    for oid in map(int, re.findall(r"I (?:moved|tried to move) object (\d+)", answer)):
        if oid not in moved:
            broken.append(f"no move of object {oid} was asked of the planner")
    for oid, said in re.findall(r"Object (\d+) is (?:probably )?an? ([a-z ]+?) \(", answer):
        extra = set(said.split()) - words.get(int(oid), set()) - {"or"}
        if extra:
            broken.append(f"object {oid} is not called {sorted(extra)}")
    return broken


@pytest.mark.parametrize(("which", "least"), [(1, 250), (2, 150)])
def test_every_answer_to_the_corpus_claims_only_what_the_robot_knows_or_did(which, least):
    robot = TalkingRobot()
    answerer = Answerer(robot)
    table = scene()
    allowed = allowed_percents(robot, table)
    answered, broken = 0, []
    for sentence in corpus.load(corpus.SETS[which]).sentences:
        try:
            meanings, reading = grammar.understand(sentence.text)
        except (grammar.NotUnderstood, grammar.UnknownWords):
            continue
        answer, _, _ = answerer.ask(meanings, scene, reading.text)
        answered += 1
        broken += [f"{sentence.text!r} -> {answer!r}: {b}"
                   for b in claims_broken(answer, robot, table, allowed)]  # fmt: skip
    assert answered > least and robot.done and robot.moves  # the check saw acts and moves
    assert broken == []


def test_the_check_catches_a_claim_the_robot_cannot_back():
    robot = TalkingRobot()
    robot.done.append(("pull", 2))
    table = scene()
    allowed = allowed_percents(robot, table)
    assert claims_broken("I did pull on object 2: it came closer.", robot, table, allowed) == []
    assert claims_broken("I did push-left on object 2.", robot, table, allowed)
    assert claims_broken("Object 9 is a box.", robot, table, allowed)
    assert claims_broken("There is no object 9 on the table.", robot, table, allowed) == []
    assert claims_broken("Object 1 is a round box (box 42 %).", robot, table, allowed)
    assert claims_broken("I moved object 3 left (push-left).", robot, table, allowed)
