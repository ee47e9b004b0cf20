"""The viewer in a real browser: the paper's figures, turning, cutting,
picking, offline HTML, the server's token and Host checks, the widget."""

from __future__ import annotations

import base64
import urllib.error
import urllib.request

import numpy as np
import pytest

from bsolid import paper, plot, shapes, viewer
from bsolid.viewer.geometry import encode

from .conftest import not_background, pixels, reddish, serving, wait_ready

#: The figures of the paper that are scenes (Fig. 1 is a basis plot).
SCENES = [name for name, _, _ in paper.FIGURES if not name.startswith("fig1")]


def _open_html(page, tmp_path, scene, name="view.html"):
    path = tmp_path / name
    viewer.save_html(path, scene)
    page.goto(path.as_uri())
    return wait_ready(page)


@pytest.mark.parametrize("name", SCENES)
def test_every_figure_of_the_paper_renders(page, tmp_path, name):
    _open_html(page, tmp_path, paper.figure(name))
    img = pixels(page)
    assert not_background(img) > 0.005 * img.shape[0] * img.shape[1], "the view is blank"
    assert page.problems == []


def test_the_item_shows_in_its_colour_and_turning_changes_the_picture(page, tmp_path):
    _open_html(page, tmp_path, plot.Scene(boxed=False).add(shapes.torus(2.0, 1.0), color="red"))
    before = pixels(page)
    assert reddish(before) > 0.05 * before.shape[0] * before.shape[1]
    box = page.locator("canvas").first.bounding_box()
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(cx, cy)
    page.mouse.down()
    for k in range(1, 11):
        page.mouse.move(cx + 20 * k, cy + 8 * k)
    page.mouse.up()
    page.wait_for_timeout(300)
    after = pixels(page)
    assert np.mean(np.abs(after - before)) > 0.01, "dragging did not turn the camera"
    page.locator("[data-testid='view-viewpoint']").click()
    page.wait_for_timeout(300)
    back = pixels(page)
    assert np.mean(np.abs(back - before)) < 0.002, "ViewPoint did not bring the camera back"
    page.locator("[data-testid='view-+z']").click()
    page.wait_for_timeout(300)
    top = pixels(page)
    # seen from above, the torus's hole is background in the middle
    h, w = top.shape[:2]
    assert not np.any(top[h // 2 - 3: h // 2 + 3, w // 2 - 3: w // 2 + 3] < 0.9)
    assert page.problems == []


def _drag_slider_to(page, testid, fraction):
    s = page.locator(f"[data-testid='{testid}']")
    b = s.bounding_box()
    page.mouse.click(b["x"] + fraction * b["width"], b["y"] + b["height"] / 2)
    page.wait_for_timeout(300)
    return float(s.input_value())


def test_the_cut_slider_cuts_the_solid_open(page, tmp_path):
    # Fig. 8's torus, cut in w (around the axis): a part of it disappears and a
    # cap (the iso-surface w = c) closes it
    _open_html(page, tmp_path, plot.Scene(boxed=False).add(shapes.torus(2.0, 1.0), color="red"))
    full = reddish(pixels(page))
    value = _drag_slider_to(page, "cut-0-w", 0.5)
    assert 0.3 < value < 0.7
    half = reddish(pixels(page))
    assert half < 0.85 * full, f"the cut did not remove part of the solid ({half} of {full} pixels)"
    assert half > 0.25 * full
    page.locator("[data-testid='cut-0-w']").press("End")  # back to the end: no cut
    page.wait_for_timeout(300)
    assert abs(reddish(pixels(page)) - full) < 0.01 * full
    assert page.problems == []


def test_transparency_per_item(page, tmp_path):
    s = shapes.torus(2.0, 1.0)
    _open_html(page, tmp_path, plot.Scene(boxed=False).add(s, color="red"))
    opaque = pixels(page)
    _drag_slider_to(page, "opacity-0", 0.1)
    faint = pixels(page)
    assert np.mean(faint) > np.mean(opaque) + 0.05, "lowering the opacity did not let the background through"
    page.locator("[data-testid='visible-0']").click()
    page.wait_for_timeout(300)
    assert not_background(pixels(page)) == 0
    assert page.problems == []


def test_colour_by_det_j_with_a_colour_bar_and_picking(page, tmp_path):
    s = paper.nurbs_example()
    _open_html(page, tmp_path, plot.Scene(boxed=False).add(s, field="det_J"))
    bar = page.locator("[data-testid='colorbar']")
    assert bar.is_visible()
    assert bar.locator("canvas").count() == 1
    box = page.locator("canvas").first.bounding_box()
    page.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    info = page.locator("[data-testid='pick-info']")
    info.wait_for(state="visible", timeout=5000)
    text = info.inner_text()
    assert "u" in text and "det J" in text, text
    assert page.problems == []


def test_the_html_file_works_with_every_network_request_blocked(page, tmp_path):
    path = tmp_path / "offline.html"
    plot.Scene().add(paper.figure("fig8a").items[1][0]).save(path)
    asked = []

    def block(route):
        if not route.request.url.startswith("file://"):
            asked.append(route.request.url)
            route.abort()
        else:
            route.continue_()

    page.route("**/*", block)
    page.goto(path.as_uri())
    wait_ready(page)
    assert asked == []
    assert not_background(pixels(page)) > 1000
    assert page.problems == []


def test_the_server_needs_its_token_and_its_host(page):
    with serving(shapes.torus(2.0, 1.0)) as (srv, url):
        assert url.startswith(f"http://127.0.0.1:{srv.port}/") and srv.token in url
        page.goto(url)
        wait_ready(page)
        assert not_background(pixels(page)) > 1000
        assert page.problems == []
        base = f"http://127.0.0.1:{srv.port}"
        for path in ["/", "/model.bsv", "/wrong-token/", f"/{srv.token[:-1]}x/model.bsv", "/bsolid-viewer.js"]:
            with pytest.raises(urllib.error.HTTPError) as e:
                urllib.request.urlopen(base + path, timeout=10)
            assert e.value.code == 403, path
        ok = urllib.request.urlopen(url + "model.bsv", timeout=10)
        assert ok.status == 200 and ok.read() == srv.blob
        # DNS rebinding: another site's name for 127.0.0.1 sends its own Host
        req = urllib.request.Request(url, headers={"Host": f"evil.example:{srv.port}"})
        with pytest.raises(urllib.error.HTTPError) as e:
            urllib.request.urlopen(req, timeout=10)
        assert e.value.code == 403
        # nothing but the three resources, and no path from the client
        with pytest.raises(urllib.error.HTTPError) as e:
            urllib.request.urlopen(url + "../../etc/passwd", timeout=10)
        assert e.value.code in (403, 404)


def test_the_widget_front_end_renders_in_the_same_harness(page, tmp_path):
    # anywidget imports the module from a blob URL and calls its default
    # export's render({model, el}); a stand-in model gives the bytes as a DataView
    data = base64.b64encode(encode(paper.first_example())).decode()
    src = base64.b64encode(viewer.bundle().encode()).decode()
    html = f"""<!DOCTYPE html><html><body style="margin:0"><div id="w" style="width:800px;height:600px"></div>
<script type="module">
const src = atob("{src}");
const code = new TextDecoder().decode(Uint8Array.from(src, (c) => c.charCodeAt(0)));
const mod = await import(URL.createObjectURL(new Blob([code], {{ type: "text/javascript" }})));
const bin = atob("{data}");
const bytes = Uint8Array.from(bin, (c) => c.charCodeAt(0));
const handlers = {{}};
const model = {{
  get: (k) => (k === "_data" ? new DataView(bytes.buffer) : undefined),
  on: (name, cb) => {{ handlers[name] = cb; }}, off: () => {{}}, send: () => {{}},
}};
await mod.default.render({{ model, el: document.getElementById("w") }});
</script></body></html>"""
    path = tmp_path / "widget.html"
    path.write_text(html)
    page.goto(path.as_uri())
    wait_ready(page)
    assert not_background(pixels(page)) > 1000
    assert page.problems == []


def test_a_triangle_mesh_shows_with_the_splines(page, tmp_path):
    trimesh = pytest.importorskip("trimesh")
    ball = trimesh.creation.icosphere(3)
    s = shapes.box((1.0, 1.0, 1.0), origin=(2.0, 0.0, 0.0))
    _open_html(page, tmp_path, plot.Scene(boxed=False).add(ball, color="red").add(plot.Lattice(s)).add(s, color="0.8"))
    assert reddish(pixels(page)) > 2000
    assert page.problems == []


def test_axes_show_with_the_stills_tick_labels(page, tmp_path):
    t = shapes.torus()
    _open_html(page, tmp_path, plot.Scene(axes=True).add(t))
    labels = page.get_by_test_id("axis-labels").locator("div")
    assert labels.count() == 18
    names = [labels.nth(k).inner_text().strip() for k in range(18) if labels.nth(k).get_attribute("data-kind") == "name"]
    assert names == ["x", "y", "z"]
    ticks = [labels.nth(k).inner_text() for k in range(5)]
    from bsolid.viewer.geometry import decode

    (lo, hi) = decode(encode(plot.Scene(axes=True).add(t)))[0]["scene"]["bounds"]
    assert ticks == [f"{x:.3g}" for x in np.linspace(np.float32(lo[0]), np.float32(hi[0]), 5)]
    # every label inside the canvas, and they move when the camera turns
    box = page.get_by_test_id("canvas").bounding_box()
    before = [labels.nth(k).bounding_box() for k in range(18)]
    for b in before:
        assert box["x"] - 40 <= b["x"] <= box["x"] + box["width"] and box["y"] <= b["y"] <= box["y"] + box["height"]
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.mouse.down()
    page.mouse.move(box["x"] + box["width"] / 2 + 120, box["y"] + box["height"] / 2, steps=5)
    page.mouse.up()
    page.wait_for_timeout(200)
    after = labels.nth(0).bounding_box()
    assert abs(after["x"] - before[0]["x"]) + abs(after["y"] - before[0]["y"]) > 5
    # without axes: no labels
    _open_html(page, tmp_path, plot.Scene().add(t), name="plain.html")
    assert page.get_by_test_id("axis-labels").locator("div").count() == 0
    assert page.problems == []
