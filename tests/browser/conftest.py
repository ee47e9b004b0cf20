"""Browser tests: Playwright driving Debian's Chromium (``make chromium``
installs it; Playwright cannot download a browser here), headless, on
SwiftShader (software WebGL). Real mouse events, real pixels."""

from __future__ import annotations

import asyncio
import base64
import io
import os
import threading
from contextlib import contextmanager

import numpy as np
import pytest

CHROMIUM = os.environ.get("BSOLID_CHROMIUM", "/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--use-gl=angle", "--use-angle=swiftshader"]
#: SwiftShader's notes about reading pixels back are not the page's errors.
_DRIVER_NOISE = ("GL Driver Message", "GPU stall due to ReadPixels")


@pytest.fixture(scope="session")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api")
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"needs Chromium at {CHROMIUM} (make chromium installs it)")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


@pytest.fixture
def page(browser):
    ctx = browser.new_context(viewport={"width": 800, "height": 600}, device_scale_factor=1)
    pg = ctx.new_page()
    problems = []

    def on_console(msg):
        if msg.type in ("error", "warning") and not any(n in msg.text for n in _DRIVER_NOISE):
            problems.append(f"{msg.type}: {msg.text}")

    pg.on("console", on_console)
    pg.on("pageerror", lambda e: problems.append(f"pageerror: {e}"))
    pg.problems = problems
    yield pg
    ctx.close()


def wait_ready(page, timeout=30000):
    """Wait for the first frame (or the page's error) and return the view's element."""
    page.wait_for_selector("[data-bsolid-ready='1'], [data-bsolid-error]", state="attached", timeout=timeout)
    el = page.locator("[data-bsolid-ready='1'], [data-bsolid-error]").first
    err = el.get_attribute("data-bsolid-error")
    assert err is None, f"the viewer failed: {err}"
    page.wait_for_timeout(300)  # a frame after the last state change
    return el


def pixels(page) -> np.ndarray:
    """The view's own pixels (the WebGL canvas, without the page's controls
    over it) as an (h, w, 3) float array in [0, 1]."""
    from matplotlib.image import imread

    url = page.evaluate("document.querySelector('#bsolid canvas, [data-bsolid-ready] canvas').toDataURL('image/png')")
    return imread(io.BytesIO(base64.b64decode(url.split(",", 1)[1])), format="png")[..., :3]


def not_background(img) -> int:
    """Pixels that are not the white background."""
    return int(np.sum(np.any(img < 0.9, axis=-1)))


def reddish(img) -> int:
    """Pixels of a red item, however it is shaded: red clearly above green and blue."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return int(np.sum((r > 0.25) & (g < 0.55 * r) & (b < 0.55 * r)))


@contextmanager
def serving(scene, **kw):
    """A ViewServer of ``scene`` (or an EditServer of an EditSession) on a
    loop in a thread: yields (server, url)."""
    from bsolid.viewer.edit import EditSession
    from bsolid.viewer.server import EditServer, ViewServer

    srv = EditServer(scene, **kw) if isinstance(scene, EditSession) else ViewServer.of(scene, **kw)
    loop = asyncio.new_event_loop()
    t = threading.Thread(target=loop.run_forever, daemon=True)
    t.start()
    try:
        url = asyncio.run_coroutine_threadsafe(srv.start(), loop).result(20)
        yield srv, url
    finally:
        asyncio.run_coroutine_threadsafe(srv.stop(), loop).result(20)
        loop.call_soon_threadsafe(loop.stop)
        t.join(10)
        loop.close()
