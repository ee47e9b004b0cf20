"""Screenshots of the paper's figures as the interactive viewer draws them
(docs/img/viewer-*.png, shown in docs/viewer.md and the README): each
figure's self-contained HTML opened in headless Chromium (SwiftShader),
a cut set with the page's own slider where the figure is Fig. 8's torus.

Run: .venv/bin/python scripts/viewer_screenshots.py [OUT_DIR]
"""

from __future__ import annotations

import os
import sys
import tempfile

from bsolid import paper, plot, viewer

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--use-gl=angle", "--use-angle=swiftshader"]

#: (file, scene, [(slider test id, fraction of its track)])
SHOTS = [
    ("viewer-fig5a", lambda: paper.figure("fig5a"), []),
    ("viewer-fig7d", lambda: paper.figure("fig7d"), []),
    ("viewer-fig8-cut", lambda: plot.Scene(view_point=(1.3, -2.4, 2.0), boxed=False).add(paper.figure("fig8a").items[1][0], field="det_J"),
     [("cut-0-w", 0.75)]),
    ("viewer-fig9a", lambda: paper.figure("fig9a"), []),
]


def main(out_dir="docs/img"):
    from playwright.sync_api import sync_playwright

    os.makedirs(out_dir, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        b = p.chromium.launch(executable_path=os.environ.get("BSOLID_CHROMIUM", "/usr/bin/chromium"), args=ARGS)
        for name, make, actions in SHOTS:
            path = os.path.join(tmp, name + ".html")
            viewer.save_html(path, make())
            pg = b.new_page(viewport={"width": 720, "height": 560}, device_scale_factor=1)
            pg.goto("file://" + path)
            pg.wait_for_selector("[data-bsolid-ready='1']", state="attached", timeout=60000)
            for testid, frac in actions:
                s = pg.locator(f"[data-testid='{testid}']")
                bb = s.bounding_box()
                pg.mouse.click(bb["x"] + frac * bb["width"], bb["y"] + bb["height"] / 2)
            pg.wait_for_timeout(500)
            pg.screenshot(path=os.path.join(out_dir, name + ".png"))
            pg.close()
            print("wrote", os.path.join(out_dir, name + ".png"))
        b.close()


if __name__ == "__main__":
    main(*sys.argv[1:])
