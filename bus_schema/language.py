"""Messages of the language service: a sentence in, an answer in words out."""

from __future__ import annotations

from bus_schema.registry import Port, register
from bus_schema.rpc import Reply, Request


class Ask(Request, tag="ask"):
    """A question or a command in English (see ``help`` for the forms), clauses joined
    by "then": "what is object 2?", "push the tall box left then pull it"."""

    text: str


class Clause(Reply):
    """One clause: its form (what_is, is_adj, which, what_happens, what_can, act, move),
    status (ok, ambiguous, refused), structured meaning and answer."""

    kind: str
    status: str
    meaning: dict
    answer: str


class AskReply(Reply):
    """status: ok; unknown_words (``unknown`` lists them); not_understood; ambiguous (a
    question back, e.g. which of two boxes); refused (no such object, not learned yet)."""

    answer: str
    status: str
    clauses: list[Clause] = []
    unknown: list[str] = []


LANGUAGE_RPC = register(
    Port(
        name="language.rpc",
        template="{robot}/language/rpc",
        kind="rpc",
        service="language",
        doc="questions and commands in English, answered in words with confidences",
        ops={Ask: AskReply},
    )
)
