"""The header that starts every published message.

A receiver counts drops from ``seq`` per ``source``: a publisher numbers its messages
0, 1, 2, ... without gaps, so any gap is a message lost on the way.
"""

from __future__ import annotations

import msgspec


class Header(msgspec.Struct, frozen=True, kw_only=True):
    """Envelope fields of a published message.

    schema: message type name (``"sim.State"``); version: that type's schema version;
    seq: per-publisher sequence number from 0; stamp: wall-clock time of publication,
    seconds since the Unix epoch; source: ``service/instance`` of the publisher;
    sim_time: simulation time in seconds the message refers to, or -1 when none.
    """

    schema: str
    version: int
    seq: int
    stamp: float
    source: str
    sim_time: float = -1.0


class Message(msgspec.Struct, frozen=True, kw_only=True):
    """Base of every published message: a ``header`` first, then the type's own fields.

    Subclasses set the class attributes ``SCHEMA`` (a dotted name) and ``VERSION``.
    """

    header: Header

    SCHEMA = "message"
    VERSION = 1


class _Enveloped(msgspec.Struct):
    """A published message seen for its header alone (msgspec skips the other fields)."""

    header: Header


_envelope = msgspec.msgpack.Decoder(_Enveloped)


def peek_header(payload: bytes) -> Header | None:
    """The header of an encoded message without decoding the rest (a frame's bytes are
    skipped, not copied); None when the payload has no valid header."""
    try:
        return _envelope.decode(payload).header
    except (msgspec.DecodeError, msgspec.ValidationError):
        return None


class SeqTracker:
    """Counts messages received and lost per publisher from header sequence numbers."""

    def __init__(self) -> None:
        self.received = 0
        self.lost = 0
        self._last: dict[str, int] = {}

    def update(self, source: str, seq: int) -> int:
        """Record one message; return how many were lost just before it (0 normally)."""
        self.received += 1
        last = self._last.get(source)
        self._last[source] = seq
        if last is None or seq <= last:
            return 0  # first message from this source, or the publisher restarted
        gap = seq - last - 1
        self.lost += gap
        return gap
