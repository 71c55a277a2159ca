"""The console's web server: the page, its state over a websocket, and the gate in front.

Built on Starlette and uvicorn. Routes:

| route | what |
|---|---|
| ``GET /`` | the page (``hut_mj/console/static/index.html``; plain HTML and JS, no build step) |
| ``GET /static/...`` | its script and style |
| ``GET /api/state`` | everything the page draws, now (JSON) |
| ``GET /api/threat.png`` | the combined threat field of the living units over the map |
| ``GET /api/plan/K.svg`` | plan K's tree (Graphviz) |
| ``WS /ws`` | the state on connecting, then an update after every decision; the page's commands and pacing controls in, each answered with a reply or the reason it was refused |

**The gate.** With a token (required for any host but the loopback, generated unless given),
every HTTP and websocket request without it is refused with 403: the token comes as ``?token=``
(the URL the console prints), then as the cookie the page gets with it. A websocket whose
``Origin`` is not the console's own host is refused too, so another web page in the same
browser cannot command the mission. A page that floods is refused past
``hut_mj.console.commands.RATE`` messages a second; nothing a page sends can stop the mission.
"""

from __future__ import annotations

import asyncio
import contextlib
import io
import json
import secrets
import threading
from http.cookies import SimpleCookie
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

from hut_mj.console.commands import RateLimit
from hut_mj.console.session import ConsoleSession

STATIC = Path(__file__).parent / "static"
LOOPBACK = ("127.0.0.1", "localhost", "::1")
COOKIE = "hut_console_token"
#: How often a connected page is checked for a newer state, s.
POLL = 0.05
#: The largest websocket frame uvicorn takes, bytes (a command is a few hundred).
WS_MAX_SIZE = 64 * 1024


def needs_token(host: str) -> bool:
    """Whether serving on ``host`` requires a token (any host but the loopback)."""
    return host not in LOOPBACK


def new_token() -> str:
    return secrets.token_urlsafe(18)


def _header(scope, name: bytes) -> str | None:
    for key, value in scope.get("headers", ()):
        if key == name:
            return value.decode("latin-1")
    return None


class TokenGate:
    """ASGI middleware: refuse every request without the token, and websockets from another
    origin (see the module docstring)."""

    def __init__(self, app, token: str | None):
        self.app, self.token = app, token

    def _given(self, scope) -> str | None:
        query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
        if query.get("token"):
            return query["token"][0]
        cookie = _header(scope, b"cookie")
        if cookie:
            jar = SimpleCookie()
            with contextlib.suppress(Exception):
                jar.load(cookie)
            if COOKIE in jar:
                return jar[COOKIE].value
        return None

    def _refusal(self, scope) -> str | None:
        if self.token is not None:
            given = self._given(scope)
            if given is None or not secrets.compare_digest(given.encode(), self.token.encode()):
                return "refused: this console needs its token; open the URL it printed (http://HOST:PORT/?token=...)"
        if scope["type"] == "websocket":
            origin, host = _header(scope, b"origin"), _header(scope, b"host")
            if origin is not None and urlsplit(origin).netloc != host:
                return f"refused: a websocket from {origin} (the console serves {host} only)"
        return None

    async def __call__(self, scope, receive, send):
        if scope["type"] not in ("http", "websocket"):
            return await self.app(scope, receive, send)
        refusal = self._refusal(scope)
        if refusal is None:
            return await self.app(scope, receive, send)
        if scope["type"] == "websocket":
            await receive()  # websocket.connect
            await send({"type": "websocket.close", "code": 1008, "reason": refusal[:120]})
            return
        body = refusal.encode()
        await send({"type": "http.response.start", "status": 403,
                    "headers": [(b"content-type", b"text/plain; charset=utf-8"),
                                (b"content-length", str(len(body)).encode())]})
        await send({"type": "http.response.body", "body": body})


def create_app(session: ConsoleSession, token: str | None = None, start: bool = True):
    """The console's ASGI application.

    Args:
        session: The session it serves.
        token: Required on every request when given.
        start: Start the session's thread when the server starts (and stop it when it stops).

    Returns:
        The application (Starlette, behind :class:`TokenGate`).
    """
    from starlette.applications import Starlette
    from starlette.responses import FileResponse, JSONResponse, Response
    from starlette.routing import Mount, Route, WebSocketRoute
    from starlette.staticfiles import StaticFiles
    from starlette.websockets import WebSocket, WebSocketDisconnect

    svgs: dict[int, bytes] = {}
    svg_lock = threading.Lock()

    async def index(request):
        response = FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-store"})
        if token is not None:
            response.set_cookie(COOKIE, token, httponly=True, samesite="strict")
        return response

    async def api_state(request):
        return JSONResponse(session.snapshot())

    def threat_png() -> bytes:
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib import image

        from hut_mj.console.state import threat_field

        field = threat_field(session.units(), session.bounds)
        buffer = io.BytesIO()
        image.imsave(buffer, field, cmap="Reds", vmin=0.0, vmax=1.0, format="png")
        return buffer.getvalue()

    async def api_threat(request):
        return Response(await asyncio.to_thread(threat_png), media_type="image/png",
                        headers={"Cache-Control": "no-store"})

    def plan_svg(k: int) -> bytes | None:
        import shutil
        import subprocess

        from planner.render import plan_tree_dot

        with svg_lock:
            if k in svgs:
                return svgs[k]
            plans = session.flight.run.plans
            if not 0 <= k < len(plans) or plans[k].plan is None:
                return None
            record = plans[k]
            dot = shutil.which("dot")
            if dot is None:
                return None
            text = plan_tree_dot(record.plan, f"plan {k} at t={record.time:.0f} s ({record.trigger})")
            done = subprocess.run([dot, "-Tsvg"], input=text.encode(), capture_output=True, timeout=60)
            if done.returncode != 0:
                return None
            svgs[k] = done.stdout
            return done.stdout

    async def api_plan(request):
        try:
            k = int(request.path_params["name"].removesuffix(".svg"))
        except ValueError:
            return Response("plan trees are /api/plan/K.svg with K a whole number", status_code=404)
        svg = await asyncio.to_thread(plan_svg, k)
        if svg is None:
            return Response(f"no tree for plan {k} (no such plan, no plan found, or Graphviz 'dot' is not installed)",
                            status_code=404)
        return Response(svg, media_type="image/svg+xml")

    async def ws(websocket: WebSocket):
        await websocket.accept()
        session.begin()
        limit = RateLimit()
        sending = asyncio.Lock()

        async def send(data) -> None:
            async with sending:
                await websocket.send_text(json.dumps(data, allow_nan=False))

        async def pump() -> None:
            snapshot = session.snapshot()
            await send(snapshot)
            version, messages, tracks = snapshot["version"], len(snapshot["messages"]), len(snapshot["tracks"])
            while True:
                await asyncio.sleep(POLL)
                if session.version == version:
                    continue
                update = session.since(messages, tracks)
                version, messages, tracks = update["version"], update["message_count"], update["track_count"]
                await send(update)

        async def listen() -> None:
            while True:
                message = await websocket.receive()
                if message["type"] == "websocket.disconnect":
                    return
                text = message.get("text")
                if text is None:
                    text = message.get("bytes") or b""
                if not limit.allow():
                    if limit.should_say():
                        await send({"type": "refused", "ok": False,
                                    "text": f"too many messages: {limit.refused} refused; the console takes "
                                            f"{limit.rate:g} a second"})
                    continue
                reply = session.submit(text)
                await send(reply.to_dict())

        tasks = [asyncio.create_task(pump()), asyncio.create_task(listen())]
        try:
            await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
        except WebSocketDisconnect:
            pass
        finally:
            for task in tasks:
                task.cancel()
            for task in tasks:
                with contextlib.suppress(asyncio.CancelledError, WebSocketDisconnect, RuntimeError, Exception):
                    await task

    @contextlib.asynccontextmanager
    async def lifespan(app):
        if start:
            session.start()
        try:
            yield
        finally:
            if start:
                await asyncio.to_thread(session.stop)

    app = Starlette(routes=[
        Route("/", index), Route("/api/state", api_state), Route("/api/threat.png", api_threat),
        Route("/api/plan/{name}", api_plan), WebSocketRoute("/ws", ws),
        Mount("/static", StaticFiles(directory=STATIC), name="static"),
    ], lifespan=lifespan)
    return TokenGate(app, token)


def url(host: str, port: int, token: str | None) -> str:
    """The console's address (with its token)."""
    shown = f"[{host}]" if ":" in host else host
    return f"http://{shown}:{port}/" + (f"?token={token}" if token else "")


def server(session: ConsoleSession, host: str = "127.0.0.1", port: int = 8765, token: str | None = None):
    """A uvicorn server of the console (``.run()`` blocks; ``.should_exit = True`` stops it).

    Raises:
        ValueError: a host other than the loopback without a token.
    """
    import uvicorn

    if needs_token(host) and not token:
        raise ValueError(f"serving on {host} needs a token: give --token or let the console generate one")
    config = uvicorn.Config(create_app(session, token), host=host, port=port, log_level="warning", ws="websockets-sansio",
                            ws_max_size=WS_MAX_SIZE, lifespan="on")
    return uvicorn.Server(config)
