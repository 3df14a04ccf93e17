"""Messages of the language service: a sentence in, an answer in words out."""

from __future__ import annotations

from bus_schema.registry import Port, register
from bus_schema.rpc import Reply, Request


class Ask(Request, tag="ask"):
    """A question or a command in English (see ``help`` for the forms), clauses joined
    by "then": "what is object 2?", "push the tall box left then pull it"."""

    text: str


class Clause(Reply):
    """One clause: its form (what_is, is_adj, which, which_most, odd_one_out,
    what_happens, what_can, act, move, effect),
    status (ok, ambiguous, refused), structured meaning and answer. ``meaning`` is free-form:
    its keys are the form's slots (an object's words, a behavior, a goal), one shape per
    ``kind``, as the grammar parsed them."""

    kind: str
    status: str
    meaning: dict
    answer: str


class Named(Reply):
    """What the robot calls an object on the table: its likeliest noun and that word's
    probability, its likeliest adjective of each pair (pair -> word) and each one's
    probability, and how sure the noun is said (``certainty``: sure, probably, or unsure:
    the runner-up ``alternative`` too close to tell apart); ``views``: the snapshots the
    words were fused from (0: perception has not seen it alone); ``stale``: not seen alone
    now, the words from its last views; ``track`` and ``box``: perception's track id and
    box (x, y, z, theta, dim_x, dim_y, dim_z; robot frame, m) of its last look (-1 and
    empty: not seen alone then), by which a viewer finds it in the objects stream."""

    id: int
    noun: str
    confidence: float
    certainty: str = "sure"
    alternative: str = ""
    adjectives: dict[str, str] = {}
    confidences: dict[str, float] = {}
    views: int = 0
    stale: bool = False
    track: int = -1
    box: list[float] = []


class AskReply(Reply):
    """status: ok; unknown_words (``unknown`` lists them); not_understood; ambiguous (a
    question back, e.g. which of two boxes); refused (no such object, not learned yet).
    ``objects``: the table as the answer saw it (empty when it looked at none)."""

    answer: str
    status: str
    clauses: list[Clause] = []
    unknown: list[str] = []
    objects: list[Named] = []


class OddOneOut(Request, tag="odd_one_out"):
    """Which object on the table does not belong (thesis 5.1), from what the robot calls
    each one (noun, adjectives) and expects of it (each behavior's likeliest effect).
    ``objects``: the simulator ids to compare (3 or more); empty: every object seen."""

    objects: list[int] = []


class Standout(Reply):
    """An attribute an object stands out on: ``key`` (noun, an adjective pair or a
    behavior), ``kind`` (noun, adjective, affordance), its ``value`` and the one every
    other object shares (``others``)."""

    key: str
    kind: str
    value: str
    others: str


class OddScore(Reply):
    id: int
    score: float
    standouts: list[Standout] = []


class OddOneOutReply(Reply):
    """``odd``: the id of the object that does not belong, -1 when no single one stands
    out (a tie, or nothing differs); ``answer``: the same in words; per object its score
    (the weighted count of its standouts, ``services/language/odd.py``); naming: the word
    models that named the objects (``noun``, ``adjective``: the setting, ``auto`` or a
    model; and per target, ``noun`` and each pair, the model used)."""

    odd: int
    answer: str
    objects: list[OddScore]
    naming: dict[str, str] = {}


class Table(Request, tag="table"):
    """The objects on the table as the robot names them now, without a question (what
    every answer's ``objects`` holds): the console's labels."""


class TableReply(Reply):
    """objects: per object on the table its words (``Named``; empty words when nothing is
    learned yet); note: why there are no words (the concept service's refusal), else
    empty; naming: the word models used (as ``OddOneOutReply.naming``)."""

    objects: list[Named]
    note: str = ""
    naming: dict[str, str] = {}


LANGUAGE_RPC = register(
    Port(
        name="language.rpc",
        template="{robot}/language/rpc",
        kind="rpc",
        service="language",
        doc="questions and commands in English, answered in words with confidences",
        users=("console",),
        ops={Ask: AskReply, OddOneOut: OddOneOutReply, Table: TableReply},
    )
)
