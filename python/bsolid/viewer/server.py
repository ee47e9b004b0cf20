"""The local server of ``bsolid view``: aiohttp on the loopback address.

It serves exactly three things under ``/<token>/``: the page, the
front-end's module and the scene's blob. The token is random per run
(``secrets.token_urlsafe``) and part of every URL; a request without it gets
403. The Host header must name the address the server listens on (a page of
another site that rebinds its DNS name to 127.0.0.1 sends its own name and
gets 403). Nothing is written, and no request names a file.

>>> from bsolid import shapes
>>> from bsolid.viewer.server import ViewServer
>>> srv = ViewServer.of(shapes.torus(2.0, 1.0))
>>> srv.host
'127.0.0.1'
"""

from __future__ import annotations

import asyncio
import collections
import hmac
import ipaddress
import secrets

from .._extras import require

__all__ = ["ViewServer", "EditServer", "LOOPBACK", "check_host"]

LOOPBACK = "127.0.0.1"

#: The view page's scripts: the module, then the model fetched beside it.
_VIEW_SCRIPT = """<script type="module">
import "./bsolid-viewer.js";
const data = fetch("model.bsv", { cache: "no-store" }).then((r) => {
  if (!r.ok) throw new Error(`the model did not load: HTTP ${r.status}`);
  return r.arrayBuffer();
});
globalThis.bsolidViewer.mount(document.getElementById("bsolid"), { data });
</script>"""

_HEADERS = {
    "Cache-Control": "no-store",
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
    "Content-Security-Policy": "default-src 'none'; script-src 'self' 'unsafe-inline'; connect-src 'self'; "
                               "style-src 'unsafe-inline'; img-src 'self' data: blob:",
}


def check_host(host, allow_remote=False) -> str:
    """The address to listen on: the loopback address unless
    ``allow_remote`` says otherwise (a ValueError that says why)."""
    if host in (None, "", LOOPBACK, "localhost"):
        return LOOPBACK
    try:
        ip = ipaddress.ip_address(host)
    except ValueError:
        raise ValueError(f"host must be an IP address, got {host!r}") from None
    if ip.is_loopback:
        return str(ip)
    if not allow_remote:
        raise ValueError(f"host {host} is not the loopback address: anyone who can reach it could read the model "
                         "(the token is sent in clear over HTTP); pass --allow-remote (allow_remote=True) to do it anyway")
    return str(ip)


class ViewServer:
    """Serve one scene's view; ``start()`` (async) binds and returns the URL.

    Parameters
    ----------
    blob : bytes
        The scene (:func:`bsolid.viewer.encode`).
    host : str
        The loopback address by default; another needs ``allow_remote=True``.
    port : int
        0 (default) for a free port chosen by the system.
    """

    def __init__(self, blob: bytes, *, host=None, port=0, allow_remote=False, title="bsolid"):
        from .. import viewer
        from .._convert import as_int

        self.host = check_host(host, allow_remote)
        self.port = as_int(port, "port", minimum=0)
        if self.port > 65535:
            raise ValueError(f"port must be from 0 to 65535, got {self.port}")
        self.blob = bytes(blob)
        self.token = secrets.token_urlsafe(24)
        self.js = viewer.bundle().encode("utf-8")
        self.page = viewer.page(title, _VIEW_SCRIPT).encode("utf-8")
        self._runner = None

    @classmethod
    def of(cls, scene, **kw):
        """A server of a scene (or of one item)."""
        from .geometry import encode

        return cls(encode(scene), **kw)

    @property
    def url(self) -> str:
        """The page's URL, with the token."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/{self.token}/"

    def _app(self):
        web = require("aiohttp.web", "view", "bsolid view")

        @web.middleware
        async def guard(request, handler):
            allowed = {f"{self.host}:{self.port}", f"[{self.host}]:{self.port}"}
            if self.host == LOOPBACK:
                allowed.add(f"localhost:{self.port}")
            if request.host not in allowed:
                return web.Response(status=403, text="403: the Host header does not name this server\n", headers=_HEADERS)
            parts = request.path.split("/", 2)
            if len(parts) < 3 or not hmac.compare_digest(parts[1].encode(), self.token.encode()):
                return web.Response(status=403, text="403: the URL lacks this server's token\n", headers=_HEADERS)
            resp = await handler(request)
            resp.headers.update(_HEADERS)
            return resp

        async def page(request):
            return web.Response(body=self.page, content_type="text/html", charset="utf-8")

        async def script(request):
            return web.Response(body=self.js, content_type="text/javascript", charset="utf-8")

        async def model(request):
            return web.Response(body=self.current_blob(), content_type="application/octet-stream")

        app = web.Application(middlewares=[guard], client_max_size=1 << 20)
        t = "/{token}/"
        app.router.add_get(t, page)
        app.router.add_get(t + "bsolid-viewer.js", script)
        app.router.add_get(t + "model.bsv", model)
        return app

    def current_blob(self):
        """The blob the page loads (the scene given)."""
        return self.blob

    async def start(self) -> str:
        """Bind and start serving; returns :attr:`url`. A port in use is an
        OSError that names it."""
        web = require("aiohttp.web", "view", "bsolid view")
        self._runner = web.AppRunner(self._app(), access_log=None, handle_signals=False)
        await self._runner.setup()
        site = web.TCPSite(self._runner, self.host, self.port, reuse_address=False)
        try:
            await site.start()
        except OSError as exc:
            await self._runner.cleanup()
            raise OSError(exc.errno, f"cannot listen on {self.host}:{self.port}: {exc.strerror or exc}") from None
        if self.port == 0:
            self.port = site._server.sockets[0].getsockname()[1]
        return self.url

    async def stop(self):
        """Stop serving and close every connection."""
        if self._runner is not None:
            await self._runner.cleanup()
            self._runner = None

    def run(self, on_ready=None):
        """Serve until interrupted (Ctrl-C): ``on_ready(url)`` is called once
        the socket listens. Returns when stopped, after closing the socket."""

        async def main():
            url = await self.start()
            try:
                if on_ready is not None:
                    on_ready(url)
                await asyncio.Event().wait()
            finally:
                await self.stop()

        try:
            asyncio.run(main())
        except KeyboardInterrupt:
            pass


#: The edit page's scripts: the module and the edit channel beside it.
_EDIT_SCRIPT = """<script type="module">
import "./bsolid-viewer.js";
const v = globalThis.bsolidViewer;
const url = new URL("ws", location.href);
url.protocol = url.protocol === "https:" ? "wss:" : "ws:";
globalThis.bsolidView = await v.edit(document.getElementById("bsolid"), v.websocketHost(url.href));
</script>"""


class EditServer(ViewServer):
    """The server of ``bsolid edit``: the view's three resources plus the
    edit channel, a WebSocket at ``/<token>/ws`` (docs/edit-protocol.md).

    On top of the view's token and Host checks, the WebSocket upgrade (the
    only state-changing request) needs an ``Origin`` equal to this server's
    own, messages are limited to :data:`~bsolid.viewer.edit.MAX_MESSAGE_BYTES`,
    and every edit goes through :class:`~bsolid.viewer.edit.EditSession`,
    which refuses anything invalid without changing the model.
    """

    def __init__(self, session, *, host=None, port=0, allow_remote=False, title="bsolid edit"):
        super().__init__(session.blob(), host=host, port=port, allow_remote=allow_remote, title=title)
        from .. import viewer

        self.session = session
        self.page = viewer.page(title, _EDIT_SCRIPT).encode("utf-8")
        self.applied = 0  # edits applied (for tests and the load test)
        self.timings = []  # seconds per applied message, model and geometry (the last 1000; benchmarks/editor.py)
        self._sockets = set()

    async def stop(self):
        """Close the edit channels, then stop serving."""
        from aiohttp import WSCloseCode

        for sock in list(self._sockets):
            await sock.close(code=WSCloseCode.GOING_AWAY, message=b"the server stops")
        await super().stop()

    def origins(self):
        """The Origin headers the edit channel accepts: this server's own."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        out = {f"http://{host}:{self.port}"}
        if self.host == LOOPBACK:
            out.add(f"http://localhost:{self.port}")
        return out

    def _app(self):
        web = require("aiohttp.web", "view", "bsolid edit")
        from .edit import MAX_MESSAGE_BYTES

        app = super()._app()

        async def ws(request):
            if request.headers.get("Origin") not in self.origins():
                return web.Response(status=403, text="403: the edit channel takes requests from this server's own page only\n")
            sock = web.WebSocketResponse(max_msg_size=MAX_MESSAGE_BYTES, heartbeat=None)
            await sock.prepare(request)
            self._sockets.add(sock)
            try:
                await self._serve_socket(sock)
            finally:
                self._sockets.discard(sock)
            return sock

        app.router.add_get("/{token}/ws", ws)
        return app

    def current_blob(self):
        """The model as it is now."""
        return self.session.blob()

    async def _serve_socket(self, sock):
        import json
        import struct

        from aiohttp import WSMsgType

        from .edit import EditError

        # the messages read but not yet applied, parsed: ("msg", data),
        # ("error", text) or None when the socket closed
        pending = collections.deque()
        arrived = asyncio.Event()

        def parsed(msg):
            if msg.type in (WSMsgType.CLOSE, WSMsgType.CLOSING, WSMsgType.CLOSED, WSMsgType.ERROR):
                return None  # closed, or a message above the size limit (aiohttp closes with 1009)
            if msg.type != WSMsgType.TEXT:
                return ("error", "messages must be JSON text")
            try:
                return ("msg", json.loads(msg.data))
            except ValueError as exc:
                return ("error", f"not JSON: {exc}")

        def is_preview(item):
            return (item is not None and item[0] == "msg" and isinstance(item[1], dict) and item[1].get("op") == "move"
                    and item[1].get("final") is False)

        async def reader():
            async for msg in sock:
                pending.append(parsed(msg))
                arrived.set()
                if pending[-1] is None:
                    return
            pending.append(None)
            arrived.set()

        task = asyncio.ensure_future(reader())
        loop = asyncio.get_running_loop()
        try:
            while True:
                if not pending:
                    arrived.clear()
                    await arrived.wait()
                item = pending.popleft()
                if item is None:
                    break
                if item[0] == "error":
                    await sock.send_str(json.dumps({"type": "error", "seq": None, "message": item[1]}))
                    continue
                data = item[1]
                # a drag's preview overtaken by a later move is skipped
                if is_preview(item) and pending and pending[0] is not None and pending[0][0] == "msg" \
                        and isinstance(pending[0][1], dict) and pending[0][1].get("op") == "move":
                    continue
                seq = data.get("seq") if isinstance(data, dict) else None
                try:
                    state, blob = await loop.run_in_executor(None, self._apply, data)
                except EditError as exc:
                    await sock.send_str(json.dumps({"type": "error", "seq": seq, "message": str(exc)}))
                    continue
                except OSError as exc:
                    await sock.send_str(json.dumps({"type": "error", "seq": seq, "message": f"the save failed: {exc.strerror or exc}"}))
                    continue
                if blob is not None:
                    await sock.send_bytes(struct.pack("<I", state["seq"] & 0xFFFFFFFF) + blob)
                await sock.send_str(json.dumps(state))
                if data.get("op") in ("save", "save_as", "export_mesh"):  # data is a dict: apply() accepted it
                    await sock.send_str(json.dumps({"type": "saved", "seq": state["seq"], "file": self.session.last_written}))
        finally:
            task.cancel()

    def _apply(self, data):
        """One message on a worker thread: the new state and, when the model
        or its picture changed, the geometry."""
        import time

        t0 = time.perf_counter()
        state = self.session.apply(data)
        self.applied += 1
        op = data.get("op")
        blob = None if op in ("save", "save_as", "export_mesh") else self.session.blob()
        self.timings.append(time.perf_counter() - t0)
        del self.timings[:-1000]
        return state, blob
