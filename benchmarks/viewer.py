"""The interactive viewer, measured (issue 12; spliced into BENCHMARKS.md under
"## Interactive views", which benchmarks/run.py keeps):

- the time from starting ``bsolid view FILE --no-browser`` to the first
  frame in headless Chromium, for the paper's solids (the browser already
  running: what a user waits for after the command);
- the sizes of the self-contained HTML files of the paper's figures;
- the frame time of a 200k-triangle model in headless Chromium on
  SwiftShader (software WebGL on the CPU: a GPU is much faster);
- the time to build the geometry on the Python side for 100^3 plot points.

    .venv/bin/python benchmarks/viewer.py
"""

from __future__ import annotations

import base64
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--use-gl=angle", "--use-angle=swiftshader"]

FRAME_PAGE = """<!DOCTYPE html><html><body style="margin:0"><div id="w" style="width:960px;height:720px"></div>
<script type="module">
const src = atob("{src}");
const code = new TextDecoder().decode(Uint8Array.from(src, (c) => c.charCodeAt(0)));
await import(URL.createObjectURL(new Blob([code], {{ type: "text/javascript" }})));
const bin = atob("{data}");
const view = await globalThis.bsolidViewer.mount(document.getElementById("w"), {{ data: Uint8Array.from(bin, (c) => c.charCodeAt(0)) }});
const gl = view.renderer.getContext();
const px = new Uint8Array(4);
const times = [];
for (let k = 0; k < 40; k++) {{
  view.camera.position.applyAxisAngle({{ x: 0, y: 0, z: 1, isVector3: true }}, 0.05);
  view.camera.lookAt(view.controls.target);
  const t = performance.now();
  view.render();
  gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);  // wait for the frame
  times.push(performance.now() - t);
}}
globalThis.frameTimes = times;
</script></body></html>"""


def _models(tmp):
    import bsolid
    from bsolid import paper, shapes

    models = {"first_example": paper.first_example(), "nurbs_example": paper.nurbs_example(), "ring_solid": paper.ring_solid(),
              "hollow_cylinder": paper.hollow_cylinder_step(4), "torus": shapes.torus(), "helix": shapes.helix(tolerance=1e-4)}
    paths = {}
    for name, s in models.items():
        paths[name] = os.path.join(tmp, name + ".json")
        bsolid.save(paths[name], s, name=name)
    return paths


def first_frame(browser, paths, repeat=3):
    rows = []
    for name, path in paths.items():
        ts = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            proc = subprocess.Popen([sys.executable, "-m", "bsolid.cli", "view", path, "--no-browser"], stdout=subprocess.PIPE, text=True)
            try:
                url = proc.stdout.readline().split(" at ", 1)[1].strip()
                t_url = time.perf_counter() - t0
                page = browser.new_page(viewport={"width": 960, "height": 720})
                page.goto(url)
                page.wait_for_selector("[data-bsolid-ready='1']", state="attached", timeout=60000)
                ts.append((time.perf_counter() - t0, t_url))
                page.close()
            finally:
                proc.terminate()
                proc.wait(10)
        best = min(ts)
        rows.append(f"| {name} | {best[0] * 1e3:.0f} ms | {best[1] * 1e3:.0f} ms |")
    return rows


def html_sizes(tmp):
    from bsolid import paper, viewer

    rows = []
    for name, _, _ in paper.FIGURES:
        if name.startswith("fig1"):
            continue
        p = viewer.save_html(os.path.join(tmp, name + ".html"), paper.figure(name))
        rows.append((name, os.path.getsize(p)))
    return rows


def frame_time(browser, tmp):
    from bsolid import plot, shapes, viewer
    from bsolid.viewer.geometry import decode, encode

    # the torus's one visible face sampled 317 x 317: 2 x 316^2 = 199,712 triangles
    blob = encode(plot.Scene().add(shapes.torus(2.0, 1.0), plot_points=(2, 317, 317), knot_lines=False))
    manifest, arrays = decode(blob)
    tris = sum(len(arrays[p["indices"]]) for it in manifest["items"] for p in it["parts"] if p["kind"] == "mesh")
    html = FRAME_PAGE.format(src=base64.b64encode(viewer.bundle().encode()).decode(), data=base64.b64encode(blob).decode())
    path = os.path.join(tmp, "frames.html")
    with open(path, "w") as f:
        f.write(html)
    page = browser.new_page(viewport={"width": 960, "height": 720})
    page.goto("file://" + path)
    page.wait_for_function("globalThis.frameTimes !== undefined", timeout=300000)
    times = page.evaluate("globalThis.frameTimes")[5:]
    page.close()
    return tris, statistics.median(times)


def python_build():
    from bsolid import paper, plot, shapes
    from bsolid.viewer.geometry import encode

    rows = []
    for name, s in [("first_example", paper.first_example()), ("torus", shapes.torus())]:
        sc = plot.Scene().add(s, plot_points=100)
        ts = []
        for _ in range(5):
            t = time.perf_counter()
            blob = encode(sc, compress=False)
            ts.append(time.perf_counter() - t)
        t = time.perf_counter()
        z = encode(sc)
        tz = time.perf_counter() - t
        rows.append(f"| {name}, 100^3 plot points | {statistics.median(ts) * 1e3:.0f} ms | {len(blob) / 1e6:.2f} MB | {tz * 1e3:.0f} ms, {len(z) / 1e6:.2f} MB |")
    return rows


def main():
    from playwright.sync_api import sync_playwright

    import bsolid

    out = ["## Interactive views", "",
           f"Made by `python benchmarks/viewer.py` (bsolid {bsolid.__version__}), headless Chromium on SwiftShader "
           "(software WebGL on this VM's 2 CPU cores; a GPU draws far faster), 960 x 720 pixels.", ""]
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        browser = p.chromium.launch(executable_path=os.environ.get("BSOLID_CHROMIUM", "/usr/bin/chromium"), args=ARGS)
        paths = _models(tmp)
        out += ["From `bsolid view FILE --no-browser` to the first frame (best of 3; the browser already running), and the part "
                "until the server printed its URL (Python's start, reading the file, building the geometry):", "",
                "| model | to the first frame | to the URL |", "|---|---|---|"]
        out += first_frame(browser, paths)
        tris, ft = frame_time(browser, tmp)
        out += ["", f"Frame time of a {tris:,}-triangle model (the torus sampled 317 x 317 on its face, smooth shaded, opaque), "
                f"median of 35 frames while turning: {ft:.1f} ms ({1000 / ft:.0f} frames per second) on SwiftShader.", ""]
        browser.close()
        sizes = html_sizes(tmp)
    out += ["Self-contained HTML files of the paper's figures (`bsolid paper` writes them; the front-end is "
            f"{len(bsolid.viewer.bundle().encode()) / 1e6:.2f} MB of each):", "",
            "| figure | " + " | ".join(n for n, _ in sizes) + " |", "|---" * (len(sizes) + 1) + "|",
            "| MB | " + " | ".join(f"{b / 1e6:.2f}" for _, b in sizes) + " |", ""]
    out += ["Building the geometry in Python (the faces sampled with exact normals, the volume grid of the cuts, the knot lines; "
            "median of 5):", "", "| scene | blob | size | gzip-compressed |", "|---|---|---|---|"]
    out += python_build()
    text = "\n".join(out) + "\n"
    bench = os.path.join(ROOT, "BENCHMARKS.md")
    old = open(bench).read()
    if "## Interactive views" in old:
        new = re.sub(r"## Interactive views\n.*?(?=\n## |\Z)", text.rstrip("\n") + "\n", old, flags=re.S)
    else:
        new = old.rstrip("\n") + "\n\n" + text
    from bsolid._files import atomic_write

    atomic_write(bench, new.encode())
    print(text)


if __name__ == "__main__":
    main()
