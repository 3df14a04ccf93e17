"""Messages of the language service: a sentence in, an answer in words out."""

from __future__ import annotations

from typing import Literal

import msgspec

from bus_schema.registry import Port, register
from bus_schema.rpc import Reply, Request
from bus_schema.words import (
    BEHAVIORS,
    KINDS,
    TOOL_BEHAVIORS,
    Adjective,
    Effect,
    Kind,
    Noun,
    NoWord,
    Pair,
)

#: What a clause asks the robot to do: a behavior, or a push or a grasp left to the robot
#: to pick (``push``: the direction the goal needs, ``grasp``: either grasp).
Action = Literal[BEHAVIORS + TOOL_BEHAVIORS + ("push", "grasp")]
Direction = Literal["left", "right", "forward", "back"]
#: How a clause ended: answered, a question back, or refused (no such object, not learned).
ClauseStatus = Literal["ok", "ambiguous", "refused"]
AskStatus = Literal["ok", "unknown_words", "not_understood", "ambiguous", "refused"]


#: Where an object is, in the robot's own frame: the most so of those described in view
#: (left, right, nearest to the robot, farthest, in the middle of a row), or, with
#: ``Ref.of``, the nearest of those on that side of the other object.
Place = Literal["left", "right", "nearest", "farthest", "middle"]


class Ref(Reply):
    """Which object a clause is about: by ``number`` (the simulator's id), ``it`` (the one
    last talked about), or by description (``noun``, ``adjectives``, and ``most``: "the
    tallest box", the one most ``most`` of those described), narrowed by where it is seen
    (``place``: "the left one"; ``place`` and ``of``: "the one to the left of the ball",
    "the box behind the cup" = farthest of it; ``near``: "the ball next to the box";
    ``between``: two objects it stands between); ``all``: every object seen ("describe
    all the objects"); ``shape``: "hook", a tool's word read from the perceived box
    (``core.tool_relations.hooked``), no learned noun ("pull the ball with the hook")."""

    number: int | None = None
    it: bool = False
    noun: Noun | NoWord = ""
    adjectives: tuple[Adjective, ...] = ()
    most: Adjective | NoWord = ""
    all: bool = False
    place: Place | NoWord = ""
    of: Ref | None = None
    near: Ref | None = None
    between: tuple[Ref, ...] = ()
    shape: Literal["hook"] | NoWord = ""


class Meaning(Reply):
    """One clause as the grammar parsed it, one of ``KINDS``: what_is, is_adj, which,
    which_most (the one most ``adjective``, of ``noun`` if given), compare (is ``ref``
    more ``adjective`` than ``other``), odd_one_out (the object that does not belong),
    what_happens, how_moves (the manner of the move ``behavior`` would make), what_can,
    act, move (``directions``, each step's multiple in ``amounts``: "a bit" 0.5), effect
    (make ``ref`` show ``effect``), cancel ("don't push the ball": what is not to be done,
    ``ref``, ``behavior`` or ``effect`` where said; nothing moves), social (a greeting or
    thanks), describe (``ref`` in general: its words and what each behavior would do; or
    every object seen), can_do (whether ``behavior`` would do what it is for, or give
    ``effect``, to ``ref`` or to each object in view; neither: what the robot can do),
    again (the last clause once more, ``times`` times, with ``ref`` in place of its
    object when said: "do that again", "what about the cup?"), clarify (``ref`` names the
    object after a question back, "the cup": the clause that asked goes on with it),
    history (what the robot did when told: last, to ``ref``, or ``behavior``), why (the
    command that asked for ``behavior`` on ``ref``), undo (the last command's object moved
    back to where it was seen before it), which_tool (which object on the table to push
    ``ref`` with by ``behavior``, and why: "what could I use to push the far box?").
    ``tool``: act, move, what_happens: the object held to push with. ``times``: act, how
    many times it is done ("push it left twice"; a move's directions are repeated instead)."""

    kind: Kind
    ref: Ref | None = None
    adjective: Adjective | NoWord = ""
    noun: Noun | NoWord = ""
    behavior: Action | NoWord = ""
    effect: Effect | NoWord = ""
    directions: tuple[Direction, ...] = ()
    amounts: tuple[float, ...] = ()
    other: Ref | None = None
    tool: Ref | None = None
    times: int = 1

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"no clause of kind {self.kind!r} (kinds: {', '.join(KINDS)})")


class Ask(Request, tag="ask"):
    """A question or a command in English (see ``help`` for the forms), clauses joined
    by "then": "what is object 2?", "push the tall box left then pull it"."""

    text: str


class Clause(Reply):
    """One clause: its ``kind`` (``KINDS``), status (ok, ambiguous, refused), its meaning
    as parsed (``Meaning``; the objects as said, not yet resolved to ids) and answer."""

    kind: Kind
    status: ClauseStatus
    meaning: Meaning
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
    noun: Noun | NoWord
    confidence: float
    certainty: Literal["sure", "probably", "unsure"] = "sure"
    alternative: Noun | NoWord = ""
    adjectives: dict[Pair, Adjective] = {}
    confidences: dict[Pair, float] = {}
    views: int = 0
    stale: bool = False
    track: int = -1
    box: list[float] = []


class Conversation(Reply):
    """The conversation as it stands after an answer: ``it``, the object "it" and "that"
    refer to now (-1: none yet); ``last``, the clause "do that again" repeats, in words
    ("" none); ``waiting``, the request a question back left waiting for a reply naming one
    object ("" none)."""

    it: int = -1
    last: str = ""
    waiting: str = ""


class AskReply(Reply):
    """status: ok; unknown_words (``unknown`` lists them, ``nearest`` the words the robot
    knows nearest each); not_understood; ambiguous (a question back, e.g. which of two
    boxes); refused (no such object, not learned yet). ``objects``: the table as the answer
    saw it (empty when it looked at none); ``corrected``: each misspelt word and the word it
    was read as (the answer says so too); ``conversation``: what "it", "again" and a reply to a
    question back mean now; ``suggestions``: after a sentence not understood or refused,
    sentences the robot would understand (each one parses), made from the sentence and
    the table as last seen."""

    answer: str
    status: AskStatus
    clauses: list[Clause] = []
    unknown: list[str] = []
    objects: list[Named] = []
    corrected: dict[str, str] = {}
    nearest: dict[str, list[str]] = {}
    conversation: Conversation = msgspec.field(default_factory=Conversation)
    suggestions: list[str] = []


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
    kind: Literal["noun", "adjective", "affordance"]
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
