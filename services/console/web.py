"""The console's web side: one page, a WebSocket of frames and state, a JSON ask.

Starlette on uvicorn, in a thread of the console's process. Routes:
``/`` the page (``static/``), ``/ws`` the page's live feed (server to page: a JSON text
message ``{"type": "frame", ...}`` then the JPEG as a binary message; ``boxes``; ``status``;
page to server: ``{"type": "view", "worker": "w1", "depth": false}``), ``POST /api/ask``
(``{"text": ...}`` -> the language's answer), ``/api/status``, ``/api/runs``, and the
run's report under ``/report/`` when the data folder has one.

Safety: bound to a loopback address, nothing is asked of a caller; bound beyond it, every
route needs the console's token (``?token=`` once, then a cookie; or the header
``X-Console-Token``), and an ask without it is refused by name (``token_required``).
A sentence is at most ``MAX_TEXT`` characters; an ask must be a same-origin JSON POST (a
page of another site cannot make the robot move through a browser that has the cookie).
The page renders every answer and name as text.
"""

from __future__ import annotations

import asyncio
import hmac
import ipaddress
import json
import logging
import secrets
import socket
import threading
import time
from pathlib import Path

import anyio
import uvicorn
from starlette.applications import Starlette
from starlette.middleware import Middleware
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, PlainTextResponse, Response
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.websockets import WebSocket, WebSocketDisconnect

from services.console.service import Console

STATIC = Path(__file__).parent / "static"
#: characters in one sentence (the longest of the grammar's examples is under 100)
MAX_TEXT = 500
COOKIE = "afford_console_token"
log = logging.getLogger("afford.console.web")


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def parse_listen(listen: str) -> tuple[str, int]:
    """``host:port`` (``[::1]:8750`` for IPv6) -> (host, port); ValueError naming it."""
    host, sep, port = listen.rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise ValueError(f"AFFORD_CONSOLE_LISTEN must be host:port, got {listen!r}")
    return host, int(port)


class Pulse:
    """Wakes every page's sender from any thread (the bus's callbacks)."""

    def __init__(self) -> None:
        self.loop: asyncio.AbstractEventLoop | None = None
        self.events: set[asyncio.Event] = set()

    def fire(self) -> None:
        loop = self.loop
        if loop is not None and not loop.is_closed():
            try:
                loop.call_soon_threadsafe(self._set)
            except RuntimeError:  # the loop closed in between (the console stopping)
                pass

    def _set(self) -> None:
        for event in self.events:
            event.set()


class TokenGate:
    """ASGI middleware: when the console has a token, every HTTP request and WebSocket
    must carry it (query ``token``, cookie, or header); a request with it in the query
    gets the cookie, so the page's own requests carry it from then on."""

    def __init__(self, app, token: str):
        self.app, self.token = app, token

    def _given(self, scope) -> tuple[str, bool]:
        query = dict(
            p.split("=", 1) for p in scope.get("query_string", b"").decode().split("&") if "=" in p
        )
        if query.get("token"):
            return query["token"], True
        headers = {k.decode().lower(): v.decode() for k, v in scope.get("headers", [])}
        if headers.get("x-console-token"):
            return headers["x-console-token"], False
        for part in headers.get("cookie", "").split(";"):
            name, _, value = part.strip().partition("=")
            if name == COOKIE:
                return value, False
        return "", False

    async def __call__(self, scope, receive, send):
        if scope["type"] not in ("http", "websocket") or not self.token:
            return await self.app(scope, receive, send)
        given, in_query = self._given(scope)
        if hmac.compare_digest(given.encode(), self.token.encode()):
            if in_query and scope["type"] == "http":
                cookie = f"{COOKIE}={self.token}; Path=/; HttpOnly; SameSite=Strict"

                async def send_with_cookie(message):
                    if message["type"] == "http.response.start":
                        message.setdefault("headers", []).append((b"set-cookie", cookie.encode()))
                    await send(message)

                return await self.app(scope, receive, send_with_cookie)
            return await self.app(scope, receive, send)
        if scope["type"] == "websocket":
            await send({"type": "websocket.close", "code": 4401, "reason": "token_required"})
            return
        why = (
            "refused: token_required: this console listens beyond 127.0.0.1, so every page "
            "and command needs its token (printed by the console at start, or "
            "AFFORD_CONSOLE_TOKEN): open the URL with ?token=..."
        )
        if scope["path"].startswith("/api/"):
            response: Response = JSONResponse(
                {"status": "refused", "code": "token_required", "answer": why}, status_code=401
            )
        else:
            response = PlainTextResponse(why, status_code=401)
        await response(scope, receive, send)


class Web:
    """The Starlette app over a ``Console``, served by uvicorn in a thread."""

    def __init__(self, console: Console, listen: str, token: str, report: Path | None):
        self.console = console
        self.host, self.port = parse_listen(listen)
        self.token = token
        self.report = report
        self.pulse = Pulse()
        console.listen(self.pulse.fire)
        self.stopping = False
        routes = [
            Route("/", self.page),
            Route("/favicon.ico", lambda _: Response(status_code=204)),
            Route("/api/ask", self.ask, methods=["POST"]),
            Route("/api/status", self.status_route),
            Route("/api/runs", self.runs),
            Route("/report/{path:path}", self.report_file),
            WebSocketRoute("/ws", self.live),
            Mount("/static", StaticFiles(directory=STATIC), name="static"),
        ]
        self.app = Starlette(routes=routes, middleware=[Middleware(TokenGate, token=token)])
        self.server: uvicorn.Server | None = None
        self.thread: threading.Thread | None = None

    # --- serving -------------------------------------------------------------------------

    def start(self, retries: int = 0, timeout: float = 15.0) -> None:
        """Serve in a thread; return once listening. A port in use: the next one, up to
        ``retries`` times (then RuntimeError naming the ports)."""
        sock = bind(self.host, self.port, retries)
        self.port = sock.getsockname()[1]  # port 0: the one the system gave
        config = uvicorn.Config(
            self.app, log_level="warning", lifespan="off", ws="websockets-sansio",
            timeout_graceful_shutdown=1, access_log=False,
        )  # fmt: skip
        self.server = uvicorn.Server(config)
        self.thread = threading.Thread(
            target=self._serve, args=(sock,), name="console http", daemon=True
        )
        self.thread.start()
        deadline = time.monotonic() + timeout
        while not self.server.started:
            if not self.thread.is_alive() or time.monotonic() > deadline:
                raise RuntimeError(f"the console's HTTP server did not start on {self.url}")
            time.sleep(0.02)

    def _serve(self, sock: socket.socket) -> None:
        try:
            self.server.run(sockets=[sock])
        except SystemExit:  # uvicorn exits on a failed start-up: start() reports it
            pass

    def stop(self) -> None:
        self.stopping = True
        self.pulse.fire()
        if self.server is not None:
            self.server.should_exit = True
        if self.thread is not None:
            self.thread.join(1.5)

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        if host in ("0.0.0.0", "[::]"):
            host = "127.0.0.1"  # where a browser on this host finds a console bound to all
        tail = f"?token={self.token}" if self.token else ""
        return f"http://{host}:{self.port}/{tail}"

    # --- routes ----------------------------------------------------------------------------

    async def page(self, request: Request) -> Response:
        return FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-store"})

    async def status_route(self, request: Request) -> Response:
        return JSONResponse(self.console.status(self.report))

    async def runs(self, request: Request) -> Response:
        return JSONResponse(await anyio.to_thread.run_sync(self.console.runs))

    async def report_file(self, request: Request) -> Response:
        if self.report is None:
            return PlainTextResponse("no report: this console has no data folder", 404)
        root = self.report.resolve()
        path = (root / request.path_params["path"]).resolve()
        if not path.is_relative_to(root) or not path.is_file():
            return PlainTextResponse("no such file in the report (afford report writes it)", 404)
        return FileResponse(path)

    async def ask(self, request: Request) -> Response:
        origin = request.headers.get("origin")
        if origin and origin.split("://", 1)[-1] != request.headers.get("host", ""):
            return self._refuse("cross_origin", f"an ask from another site ({origin}) is refused")
        if "application/json" not in request.headers.get("content-type", ""):
            return self._refuse("bad_request", 'an ask is a JSON POST: {"text": "..."}')
        try:
            body = json.loads(await request.body())
        except (ValueError, UnicodeDecodeError):
            return self._refuse("bad_request", 'the body is not JSON: {"text": "..."}')
        text = body.get("text") if isinstance(body, dict) else None
        if not isinstance(text, str) or not text.strip():
            return self._refuse("bad_request", "`text` must be a sentence (a non-empty string)")
        if len(text) > MAX_TEXT:
            return self._refuse(
                "too_long", f"a sentence is at most {MAX_TEXT} characters, got {len(text)}", 413
            )
        started = time.perf_counter()
        reply = await anyio.to_thread.run_sync(self.console.ask, text)
        reply["console_ms"] = round(1e3 * (time.perf_counter() - started), 1)
        return JSONResponse(reply)

    @staticmethod
    def _refuse(code: str, message: str, status: int = 400) -> Response:
        return JSONResponse(
            {"status": "refused", "code": code, "answer": f"refused: {code}: {message}"},
            status_code=status,
        )

    # --- the live feed -----------------------------------------------------------------------

    async def live(self, ws: WebSocket) -> None:
        origin = ws.headers.get("origin")
        if origin and origin.split("://", 1)[-1] != ws.headers.get("host", ""):
            await ws.close(code=4403, reason="cross_origin")  # another site's page: no view
            return
        await ws.accept()
        self.pulse.loop = asyncio.get_running_loop()
        view = {"worker": self.console.worker, "depth": False}
        feed = self.console.feed(view["worker"])
        await anyio.to_thread.run_sync(feed.join, False)
        event = asyncio.Event()
        self.pulse.events.add(event)
        receiver = asyncio.create_task(self._receive(ws, view, event))
        try:
            await self._send_loop(ws, view, event, receiver)
        except (WebSocketDisconnect, RuntimeError):
            pass  # the page went away
        finally:
            self.pulse.events.discard(event)
            receiver.cancel()
            feed = self.console.feed(view["worker"])
            await anyio.to_thread.run_sync(feed.leave, view["depth"])

    async def _receive(self, ws: WebSocket, view: dict, event: asyncio.Event) -> None:
        """The page's view changes: another worker, depth on or off."""
        while True:
            try:
                message = await ws.receive_json()
            except (WebSocketDisconnect, ValueError, RuntimeError):
                view["gone"] = True
                event.set()
                return
            if not isinstance(message, dict) or message.get("type") != "view":
                continue
            worker = message.get("worker") or None
            worker = None if worker == "main" else worker
            depth = bool(message.get("depth"))
            if not (worker is None or isinstance(worker, str)) or (
                worker is not None and not worker.replace("-", "").replace("_", "").isalnum()
            ):
                continue
            old = self.console.feed(view["worker"])
            new = self.console.feed(worker)
            await anyio.to_thread.run_sync(new.join, depth)
            await anyio.to_thread.run_sync(old.leave, view["depth"])
            view.update(worker=worker, depth=depth, changed=True)
            event.set()

    async def _send_loop(self, ws, view: dict, event: asyncio.Event, receiver) -> None:
        sent = {"rgb": -1, "depth": -1, "boxes": -1, "status": -1}
        while not self.stopping and not view.get("gone"):
            try:
                await asyncio.wait_for(event.wait(), timeout=1.0)
            except TimeoutError:
                pass
            event.clear()
            if view.pop("changed", False):
                sent.update(rgb=-1, depth=-1, boxes=-1)
            feed = self.console.feed(view["worker"])
            kind = "depth" if view["depth"] else "rgb"
            frame = feed.jpeg[kind]
            if frame is not None and frame[0] != sent[kind]:
                seq, sim_time, data = frame
                await ws.send_text(json.dumps({
                    "type": "frame", "kind": kind, "seq": seq, "sim_time": sim_time,
                    "worker": view["worker"] or "main",
                }))  # fmt: skip
                await ws.send_bytes(data)
                sent[kind] = seq
                self.console.frames_sent += 1
            boxes_seq, boxes = feed.boxes
            if boxes_seq != sent["boxes"]:
                objects = [{k: v for k, v in b.items() if k != "_box"} for b in boxes]
                await ws.send_text(json.dumps({"type": "boxes", "objects": objects}))
                sent["boxes"] = boxes_seq
            status = self.console.status(self.report)
            if status["version"] != sent["status"]:
                status["type"] = "status"
                status["token_required"] = bool(self.token)
                await ws.send_text(json.dumps(status))
                sent["status"] = status["version"]
        await ws.close()


def bind(host: str, port: int, retries: int) -> socket.socket:
    """A listening TCP socket on ``host``: ``port``, else the next free one of the
    ``retries`` after it (port 0: any). RuntimeError naming the ports tried."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    tried = []
    for candidate in [port] if port == 0 else range(port, port + retries + 1):
        sock = socket.socket(family, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind((host, candidate))
            sock.listen(64)
        except OSError as exc:
            sock.close()
            tried.append(f"{candidate} ({exc.strerror})")
            continue
        if tried:
            log.warning("port %s in use: the console listens on %d", port, candidate)
        return sock
    raise RuntimeError(
        f"the console cannot listen on {host}: tried ports {', '.join(tried)}; "
        "set AFFORD_CONSOLE_LISTEN to a free host:port"
    )


def make_token(host: str, configured: str) -> str:
    """The token a console asks for: the configured one, else a fresh one when bound
    beyond loopback (printed at start), else none."""
    if configured:
        return configured
    return "" if is_loopback(host) else secrets.token_urlsafe(18)
