"""A test-only service for the plumbing tests: ``python -m tests.echo_service``.

RPC ``icub/echo[/<i>]/rpc``: echo (text, finite values, an optional array), rendezvous
(returns only once ``n`` requests are inside the handler at the same time: proof that
queries are served concurrently), fail (raises a domain exception or a bug).
Stream ``icub/echo[/<i>]/ticks``: a Tick every ``1/tick_hz`` seconds when tick_hz > 0.
"""

from __future__ import annotations

import dataclasses
import sys
import threading
import time

import numpy as np

from bus_schema.arrays import NDArray, decode_array
from bus_schema.errors import Unreachable
from bus_schema.header import Message
from bus_schema.registry import Port, register
from bus_schema.rpc import Reply, Request
from services.common.config import ServiceConfig, load_config
from services.common.node import Node, run_service


class Echo(Request, tag="echo"):
    """Echo the text; sum the values; report the array's shape and sum."""

    text: str
    values: list[float] = []
    array: NDArray | None = None


class EchoReply(Reply):
    text: str
    total: float
    shape: list[int]
    array_sum: float


class Rendezvous(Request, tag="rendezvous"):
    """Return once ``n`` rendezvous requests are in the handler together (or time out)."""

    n: int
    timeout: float = 10.0


class RendezvousReply(Reply):
    met: bool


class Fail(Request, tag="fail"):
    """Raise: ``kind`` 'unreachable' (a domain error), 'slip' (mapped), 'bug' (internal)."""

    kind: str


class Slip(Exception):
    """A domain exception that does not subclass RequestError: mapped by the server."""


class Tick(Message):
    SCHEMA = "test.Tick"
    VERSION = 1
    count: int


ECHO_RPC = register(
    Port(
        name="echo.rpc",
        template="{robot}/echo[/{instance}]/rpc",
        kind="rpc",
        service="echo",
        doc="test-only service for the plumbing tests",
        ops={Echo: EchoReply, Rendezvous: RendezvousReply, Fail: EchoReply},
    )
)


@dataclasses.dataclass(frozen=True)
class EchoConfig(ServiceConfig):
    tick_hz: float = 0.0


def build(node: Node, config: EchoConfig) -> None:
    barriers: dict[int, threading.Barrier] = {}
    lock = threading.Lock()

    def echo(req: Echo) -> EchoReply:
        shape, array_sum = [], 0.0
        if req.array is not None:
            array = decode_array(req.array, "array", finite=True)
            shape, array_sum = list(array.shape), float(np.sum(array, dtype=np.float64))
        return EchoReply(
            text=req.text, total=float(sum(req.values)), shape=shape, array_sum=array_sum
        )

    def rendezvous(req: Rendezvous) -> RendezvousReply:
        with lock:
            barrier = barriers.setdefault(req.n, threading.Barrier(req.n))
        try:
            barrier.wait(req.timeout)
        except threading.BrokenBarrierError:
            return RendezvousReply(met=False)
        return RendezvousReply(met=True)

    def fail(req: Fail) -> EchoReply:
        if req.kind == "unreachable":
            raise Unreachable("the object is 2 m away", field="kind")
        if req.kind == "slip":
            raise Slip("it slipped")
        raise ZeroDivisionError("a bug in the handler")

    node.rpc(ECHO_RPC, {Echo: echo, Rendezvous: rendezvous, Fail: fail}, errors={Slip: "conflict"})
    if config.tick_hz > 0:
        ticks = node.publisher(node.key("ticks"), Tick, congestion="block")

        def loop() -> None:
            # on a fixed schedule, as `afford write --rate`: a tick made late by a busy CPU
            # does not delay the next ones (waiting 1/tick_hz after each drifted to 15 Hz
            # beside a CPU hog, and the hz test read that right as not 20 Hz)
            count, started = 0, time.monotonic()
            while not node.stop.wait(max(0.0, started + (count + 1) / config.tick_hz
                                         - time.monotonic())):  # fmt: skip
                ticks.publish(count=count)
                count += 1

        thread = threading.Thread(target=loop, name="ticks", daemon=True)
        thread.start()
        node.on_close(lambda: thread.join(2.0))


def main() -> int:
    config = load_config(EchoConfig, "echo")
    return run_service("echo", config, lambda node: build(node, config))


if __name__ == "__main__":
    sys.exit(main())
