"""Ports every deployment has: liveliness tokens and the router's RPC port."""

from __future__ import annotations

from bus_schema.registry import Port, register
from bus_schema.rpc import Reply, Request


class RouterInfoRequest(Request, tag="info"):
    """Describe the router: its Zenoh id, where it listens, the sessions connected to it."""


class RouterInfo(Reply):
    """zid: the router's Zenoh id; listen: its endpoints; peers/routers/clients: connected ids."""

    zid: str
    listen: list[str]
    uptime: float
    routers: list[str]
    peers: list[str]


ALIVE = register(
    Port(
        name="alive",
        template="{robot}/alive/{service}/{instance}",
        kind="liveliness",
        service="*",
        doc="liveliness token of each running service instance (instance 'main' when unscaled)",
    )
)

ROUTER_RPC = register(
    Port(
        name="router.rpc",
        template="{robot}/router/rpc",
        kind="rpc",
        service="router",
        doc="the Zenoh router's own port: ping, help, info",
        ops={RouterInfoRequest: RouterInfo},
    )
)
