"""Start the console: ``python -m services.console``.

Serves the web page on AFFORD_CONSOLE_LISTEN (default 127.0.0.1:8750) and
``icub/console/rpc`` (info: the page's URL). Reads the Kinect's and perception's streams of
the worker a page looks at, the planner's and the experiment's progress, the liveliness of
every service, and asks the language service.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

from bus_schema import console as msg
from services.common.config import ServiceConfig, load_config
from services.common.node import Node, run_service
from services.console.service import Console
from services.console.web import Web, make_token, parse_listen


@dataclasses.dataclass(frozen=True)
class ConsoleConfig(ServiceConfig):
    """console_listen: host:port of the page (a host beyond loopback makes every page and
    command need the token); console_token: that token (empty: a fresh one printed at
    start when it is needed); console_fps: the most frames a second sent to a page;
    console_table_every: seconds between two asks of the language's names while a page
    looks; console_port_retries: the ports after console_listen's tried when it is in use
    (another console, a test's stack: ``afford console`` prints the one it took)."""

    console_listen: str = "127.0.0.1:8750"
    console_token: str = ""
    console_fps: float = 15.0
    console_table_every: float = 1.0
    console_port_retries: int = 10


def build(node: Node, config: ConsoleConfig) -> Web:
    host, _ = parse_listen(config.console_listen)
    token = make_token(host, config.console_token)
    console = Console(node, fps=config.console_fps, table_every=config.console_table_every)
    report = Path(config.data_dir) / "report"
    web = Web(console, config.console_listen, token, report)
    web.start(retries=config.console_port_retries)
    node.on_close(web.stop)

    def info(_: msg.ConsoleInfo) -> msg.ConsoleInfoReply:
        return msg.ConsoleInfoReply(
            url=web.url, listen=f"{web.host}:{web.port}", token_required=bool(token),
            viewers=console.viewers(), frames_sent=console.frames_sent,
            worker=console.worker or "main",
        )  # fmt: skip

    node.rpc(msg.CONSOLE_RPC, {msg.ConsoleInfo: info})
    node.log.info("the console's page: %s", web.url)
    return web


def main() -> int:
    config = load_config(ConsoleConfig, "console")
    parse_listen(config.console_listen)  # a bad address is named before anything starts
    return run_service("console", config, lambda node: build(node, config))


if __name__ == "__main__":
    sys.exit(main())
