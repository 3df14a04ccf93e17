"""Start the Zenoh router: ``python -m services.router``.

A Python session in router mode listening on ``AFFORD_ROUTER_LISTEN`` (default
tcp/127.0.0.1:7447). It also serves ``icub/router/rpc`` (``afford rpc icub/router/rpc help``) and a
liveliness token, so ``afford list`` and the launcher see it like any other service.
"""

from __future__ import annotations

import dataclasses
import sys
import time

import zenoh

from bus_schema import keys
from bus_schema.common import ROUTER_RPC, RouterInfo, RouterInfoRequest
from services.common.bus import router_config
from services.common.config import ServiceConfig, load_config
from services.common.node import Node, run_service


@dataclasses.dataclass(frozen=True)
class RouterConfig(ServiceConfig):
    """router_listen: comma-separated Zenoh endpoints to listen on."""

    router_listen: str = "tcp/127.0.0.1:7447"

    @property
    def listen(self) -> list[str]:
        return [e.strip() for e in self.router_listen.split(",") if e.strip()]


def build(node: Node, config: RouterConfig) -> None:
    started = time.monotonic()

    def info(_: RouterInfoRequest) -> RouterInfo:
        session_info = node.session.info
        return RouterInfo(
            zid=str(session_info.zid()),
            listen=config.listen,
            uptime=time.monotonic() - started,
            routers=[str(z) for z in session_info.routers_zid()],
            peers=[str(z) for z in session_info.peers_zid()],
        )

    node.rpc(ROUTER_RPC, {RouterInfoRequest: info}, key=keys.router_rpc(config.robot))


def main() -> int:
    config = load_config(RouterConfig, "router")

    def open_router() -> zenoh.Session:
        try:
            return zenoh.open(router_config(config.listen))
        except zenoh.ZError as exc:
            raise SystemExit(f"router: cannot listen on {config.listen}: {exc}") from None

    return run_service("router", config, lambda node: build(node, config), open_bus=open_router)


if __name__ == "__main__":
    sys.exit(main())
