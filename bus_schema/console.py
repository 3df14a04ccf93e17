"""Messages of the console service: the web page's address, for `afford console`."""

from __future__ import annotations

from bus_schema.registry import Port, register
from bus_schema.rpc import Reply, Request


class ConsoleInfo(Request, tag="info"):
    """Where the console's web page is and who is looking at it."""


class ConsoleInfoReply(Reply):
    """url: the page's address (with ``?token=...`` when it asks for one: a console bound
    beyond 127.0.0.1); listen: host:port it is bound to; token_required: whether commands
    and pages need the token; viewers: pages connected now; frames_sent: images sent to
    them since start; worker: the simulator worker the language acts on."""

    url: str
    listen: str
    token_required: bool
    viewers: int
    frames_sent: int
    worker: str


CONSOLE_RPC = register(
    Port(
        name="console.rpc",
        template="{robot}/console/rpc",
        kind="rpc",
        service="console",
        doc="the browser console's address and viewers",
        ops={ConsoleInfo: ConsoleInfoReply},
    )
)
