"""The page's server: starlette and uvicorn in a thread of their own, beside the simulation.

Everything the page is sent goes into a ``Hub`` as JSON text: the run's thread only appends
(an event is its log line, encoded once for the log and the page), the server's thread
gathers what came in each ``period`` (50 ms) into one frame. The hub keeps every frame and
each connected page a cursor into them, so a page that connects late first gets the whole
story, and one that disconnects leaves nothing behind. Commands from a page go to
``on_command`` (text, sender) untouched: the simulation thread parses and applies them
between steps.
"""

from __future__ import annotations

import json
import secrets
import socket
import threading
import time
from importlib import resources
from typing import Callable

from skillweave.errors import InputError

LOCAL_HOSTS = ("127.0.0.1", "localhost", "::1")


class MonitorUnavailable(InputError, RuntimeError):
    """The page cannot be served where asked (the port is taken, the host is not ours)."""


class Hub:
    """The messages of one monitor, shared by the thread that writes them and the server.

    A frame is ``{"w": wall time its first message came in, "m": [messages]}``: the page
    measures how late it learns of a message from ``w`` (an upper bound for every message of
    the frame), without a clock read or a re-encoding per message in the run's thread.
    """

    def __init__(self):
        self._frames: list[str] = []
        self._pending: list[str] = []
        self._since = 0.0
        self._lock = threading.Lock()

    def put(self, message: dict) -> None:
        self.put_text(json.dumps(message, separators=(",", ":"), default=str))

    def put_text(self, text: str) -> None:
        """Add one message already encoded as a JSON object."""
        with self._lock:
            if not self._pending:
                self._since = time.time()
            self._pending.append(text)

    def __len__(self) -> int:
        """Frames so far, counting the one still gathering."""
        return len(self._frames) + bool(self._pending)

    def since(self, cursor: int) -> tuple[list[str], int]:
        """The frames after ``cursor`` (closing the one gathering) and the new cursor."""
        with self._lock:
            if self._pending:
                self._frames.append(f'{{"w":{self._since!r},"m":[{",".join(self._pending)}]}}')
                self._pending = []
            return self._frames[cursor:], len(self._frames)


def parse_address(text: str) -> tuple[str, int]:
    """``8765`` or ``HOST:8765`` -> (host, port); the host defaults to 127.0.0.1."""
    host, _, port = text.rpartition(":")
    if not port.isdigit() or not 0 <= int(port) <= 65535:
        raise ValueError(f"{text!r} is not [HOST:]PORT")
    return (host.strip("[]") or "127.0.0.1"), int(port)


class MonitorServer:
    """Serves the page and its WebSocket on ``host:port`` (port 0: any free port).

    Off the loopback address a token is required: it is part of the URL printed.
    """

    def __init__(self, hub: Hub, on_command: Callable[[str, str], None], host: str = "127.0.0.1",
                 port: int = 0, token: str | None = None, period: float = 0.05):
        import uvicorn  # the web stack (0.15 s) loads when a page is served, not with the shell

        self.hub = hub
        self.on_command = on_command
        self.period = period
        self.token = token if token is not None else (
            None if host in LOCAL_HOSTS else secrets.token_urlsafe(16))
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        self._socket = socket.socket(family, socket.SOCK_STREAM)
        self._socket.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self._socket.bind((host, port))
        except OSError as e:
            self._socket.close()
            raise MonitorUnavailable(f"cannot serve the monitor on {host}:{port}: {e.strerror or e}") from None
        self.host, self.port = host, self._socket.getsockname()[1]
        config = uvicorn.Config(self._app(), log_level="warning", lifespan="off", ws="websockets-sansio",
                                ws_per_message_deflate=False)  # the page is near: compressing costs more than it saves
        self._server = uvicorn.Server(config)
        self._cursors: dict[int, int] = {}   # per connected page: how much it was sent
        self._thread = threading.Thread(target=self._server.run, kwargs={"sockets": [self._socket]},
                                        name=f"monitor:{self.port}", daemon=True)

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/" + (f"?token={self.token}" if self.token else "")

    def start(self) -> "MonitorServer":
        self._thread.start()
        while not self._server.started and self._thread.is_alive():
            time.sleep(0.01)
        return self

    def stop(self, flush: float = 2.0) -> None:
        """Stop serving, once every connected page got everything (at most ``flush`` s)."""
        deadline = time.monotonic() + flush
        while any(c < len(self.hub) for c in self._cursors.values()) and time.monotonic() < deadline:
            time.sleep(0.01)
        self._server.should_exit = True
        self._thread.join(timeout=5)
        self._socket.close()

    def __enter__(self) -> "MonitorServer":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    # -- the web application ------------------------------------------------------------

    def _allowed(self, params) -> bool:
        return self.token is None or secrets.compare_digest(params.get("token", ""), self.token)

    def _app(self):
        from starlette.applications import Starlette  # (see __init__)
        from starlette.responses import HTMLResponse, PlainTextResponse
        from starlette.routing import Mount, Route, WebSocketRoute
        from starlette.staticfiles import StaticFiles

        static = resources.files("skillweave.shell.monitor") / "static"
        page = (static / "index.html").read_text(encoding="utf-8")

        async def index(request):
            if not self._allowed(request.query_params):
                return PlainTextResponse("this monitor needs its token: use the URL it printed", 403)
            return HTMLResponse(page)

        return Starlette(routes=[Route("/", index), WebSocketRoute("/ws", self._socket_endpoint),
                                 Mount("/static", StaticFiles(directory=str(static)), name="static")])

    async def _socket_endpoint(self, ws) -> None:
        import asyncio  # (see __init__)

        from starlette.websockets import WebSocketDisconnect

        if not self._allowed(ws.query_params):
            await ws.close(code=1008)
            return
        await ws.accept()
        sender = f"page {ws.client.host}:{ws.client.port}" if ws.client else "page"

        async def receive() -> None:
            while True:
                self.on_command(await ws.receive_text(), sender)

        receiving = asyncio.create_task(receive())
        key, cursor = id(ws), 0
        self._cursors[key] = 0
        try:
            while not receiving.done():
                batch, cursor = self.hub.since(cursor)
                if batch:
                    await ws.send_text("[" + ",".join(batch) + "]")
                self._cursors[key] = cursor
                await asyncio.sleep(self.period)
        except (WebSocketDisconnect, RuntimeError, OSError):
            pass  # the page went away: nothing in the run depends on it
        finally:
            self._cursors.pop(key, None)
            receiving.cancel()
