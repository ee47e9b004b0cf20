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
import hmac
import ipaddress
import secrets

from .._extras import require

__all__ = ["ViewServer", "LOOPBACK", "check_host"]

LOOPBACK = "127.0.0.1"

_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<link rel="icon" href="data:,">
<title>{title}</title>
<style>html, body {{ margin: 0; height: 100%; background: #fff; }} #bsolid {{ position: fixed; inset: 0; }}</style>
</head>
<body>
<div id="bsolid"></div>
<script type="module">
import "./bsolid-viewer.js";
const data = fetch("model.bsv", {{ cache: "no-store" }}).then((r) => {{
  if (!r.ok) throw new Error(`the model did not load: HTTP ${{r.status}}`);
  return r.arrayBuffer();
}});
globalThis.bsolidViewer.mount(document.getElementById("bsolid"), {{ data }});
</script>
</body>
</html>
"""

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
        import html

        self.page = _PAGE.format(title=html.escape(title)).encode("utf-8")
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
            return web.Response(body=self.blob, content_type="application/octet-stream")

        app = web.Application(middlewares=[guard], client_max_size=1 << 20)
        t = "/{token}/"
        app.router.add_get(t, page)
        app.router.add_get(t + "bsolid-viewer.js", script)
        app.router.add_get(t + "model.bsv", model)
        return app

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
