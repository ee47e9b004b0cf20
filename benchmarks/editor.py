"""The editor, measured (issue 13; spliced into BENCHMARKS.md under
"## Editing", which benchmarks/run.py keeps): the time from an edit
message leaving the page to the new geometry being drawn, median and 95th
percentile over a scripted drag (real mouse events on the gizmo, 60 steps
16 ms apart), for the paper's solids and a 20^3 cubic NURBS solid at its
default plot points, in headless Chromium on SwiftShader. Messages whose
reply was overtaken by a newer one (dropped as stale, by design) are counted
apart.

    .venv/bin/python benchmarks/editor.py
"""

from __future__ import annotations

import os
import re
import statistics
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--use-gl=angle", "--use-angle=swiftshader"]

# injected before the page's scripts (devtools, so the page's CSP does not apply)
HOOK = """
window.__sent = {}; window.__drawn = {};
const send = WebSocket.prototype.send;
WebSocket.prototype.send = function (d) {
  try { const m = JSON.parse(d); if (m.seq != null) window.__sent[m.seq] = performance.now(); } catch (e) {}
  return send.call(this, d);
};
new MutationObserver((records) => {
  for (const r of records) {
    const s = r.target.dataset && r.target.dataset.bsolidGeometrySeq;
    if (s && !(s in window.__drawn)) requestAnimationFrame(() => { window.__drawn[s] = performance.now(); });
  }
}).observe(document, { subtree: true, attributes: true, attributeFilter: ["data-bsolid-geometry-seq"] });
"""


def _serve(session):
    import asyncio

    from bsolid.viewer.server import EditServer

    srv = EditServer(session)
    loop = asyncio.new_event_loop()
    t = threading.Thread(target=loop.run_forever, daemon=True)
    t.start()
    url = asyncio.run_coroutine_threadsafe(srv.start(), loop).result(30)

    def stop():
        asyncio.run_coroutine_threadsafe(srv.stop(), loop).result(30)
        loop.call_soon_threadsafe(loop.stop)
        t.join(10)

    return srv, url, stop


def drag(browser, name, solid, index, tmp):
    import bsolid
    from bsolid.viewer.edit import EditSession

    path = os.path.join(tmp, name + ".json")
    bsolid.save(path, solid, name=name)
    srv, url, stop = _serve(EditSession(path))
    try:
        page = browser.new_page(viewport={"width": 1100, "height": 800})
        page.add_init_script(HOOK)
        page.goto(url)
        page.wait_for_selector("[data-bsolid-ready='1']", state="attached", timeout=120000)
        page.evaluate(f"bsolidView.selectIndices([{list(index)}])")
        page.wait_for_timeout(500)
        pos = page.evaluate("bsolidView.gizmoScreenPosition()")
        page.evaluate("window.__sent = {}; window.__drawn = {};")
        page.mouse.move(pos["x"], pos["y"])
        page.mouse.down()
        for k in range(1, 61):
            page.mouse.move(pos["x"] + 2 * k, pos["y"] - 1.5 * k)
            page.wait_for_timeout(16)
        page.mouse.up()
        page.wait_for_timeout(3000)
        sent, drawn = page.evaluate("[window.__sent, window.__drawn]")
        frame = page.evaluate("""() => { const v = globalThis.bsolidView; const gl = v.renderer.getContext(); const px = new Uint8Array(4);
          const out = []; for (let k = 0; k < 8; k++) { const t = performance.now(); v.render();
          gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px); out.push(performance.now() - t); } return out; }""")
        page.close()
    finally:
        stop()
    lat = [drawn[s] - t for s, t in sent.items() if s in drawn]
    server = [1e3 * t for t in srv.timings[1:]]
    return len(sent), lat, statistics.median(server), statistics.median(frame)


def main():
    from playwright.sync_api import sync_playwright

    import bsolid
    import run as R
    from bsolid import paper, shapes

    cases = [("first_example", paper.first_example(), (4, 2, 2)), ("nurbs_example", paper.nurbs_example(), (4, 2, 2)),
             ("ring_solid", paper.ring_solid(), (2, 4, 0)), ("hollow_cylinder", paper.hollow_cylinder_step(4), (2, 4, 0)),
             ("torus", shapes.torus(), (1, 4, 4)), ("cubic NURBS 20^3", R.cubic_nurbs(20), (10, 10, 19))]
    rows = []
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        b = p.chromium.launch(executable_path=os.environ.get("BSOLID_CHROMIUM", "/usr/bin/chromium"), args=ARGS)
        for name, s, idx in cases:
            n, lat, server, frame = drag(b, name, s, idx, tmp)
            q = statistics.quantiles(lat, n=20) if len(lat) >= 2 else [float("nan")] * 19
            rows.append(f"| {name} | {s.control_points.shape[:-1]} | {n} | {len(lat)} | {statistics.median(lat):.0f} ms | {q[18]:.0f} ms "
                        f"| {server:.0f} ms | {frame:.0f} ms |")
            print(rows[-1], flush=True)
        b.close()
    text = "\n".join([
        "## Editing", "",
        f"Made by `python benchmarks/editor.py` (bsolid {bsolid.__version__}): a scripted drag of one control point with the gizmo "
        "(60 mouse moves 16 ms apart) in `bsolid edit`'s page, headless Chromium on SwiftShader (software WebGL on this VM's 2 cores, "
        "shared with the server). Latency: from the edit message leaving the page to the frame that draws its geometry. "
        "Messages sent minus drawn: the drag's positions overtaken by newer ones (skipped by the server or dropped as stale by "
        "the page, by design).", "",
        "| solid | net | messages sent | drawn | median | 95th percentile | server per edit (median) | one frame at full resolution (median) |",
        "|---|---|---|---|---|---|---|---|", *rows, "",
        "Targets (issue 13): under 30 ms median and under 100 ms at the 95th percentile. The last two columns split the latency: "
        "the server's part, and one frame of the page on this renderer (a software renderer here: a GPU draws a frame in a few "
        "milliseconds).", ""])
    bench = os.path.join(ROOT, "BENCHMARKS.md")
    old = open(bench).read()
    new = (re.sub(r"## Editing\n.*?(?=\n## |\Z)", text.rstrip("\n") + "\n", old, flags=re.S) if "## Editing" in old
           else old.rstrip("\n") + "\n\n" + text)
    from bsolid._files import atomic_write

    atomic_write(bench, new.encode())
    print(text)


if __name__ == "__main__":
    main()
