"""The editor in a real browser (bsolid edit's page), with real mouse
events: drag a control point with the gizmo, type a weight, undo, save."""

from __future__ import annotations

import numpy as np
import pytest  # noqa: F401 - importorskip

import bsolid
from bsolid import io, paper
from bsolid.viewer.edit import EditSession

from json_numbers import changed_numbers

from .conftest import pixels, serving, wait_ready


def _shot(page, name):
    """Keep a screenshot for docs/editing.md when BSOLID_SHOTS names a folder
    (``BSOLID_SHOTS=docs/img pytest tests/browser/test_editor.py``)."""
    import os

    folder = os.environ.get("BSOLID_SHOTS")
    if folder:
        page.screenshot(path=os.path.join(folder, f"{name}.png"))


def _drag_gizmo(page, steps, dx, dy):
    """Real mouse events: press on the gizmo's centre, move by (dx, dy)
    pixels ``steps`` times, release."""
    pos = page.evaluate("bsolidView.gizmoScreenPosition()")
    page.mouse.move(pos["x"], pos["y"])
    page.mouse.down()
    for k in range(1, steps + 1):
        page.mouse.move(pos["x"] + dx * k, pos["y"] + dy * k)
        page.wait_for_timeout(30)
    page.mouse.up()


def _seq(page):
    return int(page.locator("[data-bsolid-ready]").first.get_attribute("data-bsolid-geometry-seq") or 0)


def _wait(page, cond, timeout=20.0, what="the page"):
    """Poll ``cond()`` (the page's CSP has no eval, so no wait_for_function)."""
    import time

    end = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > end:
            raise AssertionError(f"timed out waiting for {what}")
        page.wait_for_timeout(50)


def _wait_seq_above(page, seq):
    _wait(page, lambda: _seq(page) > seq, what=f"a geometry after seq {seq}")
    page.wait_for_timeout(200)


def test_drag_a_control_point_with_the_gizmo_then_save(page, tmp_path):
    # Fig. 7's exact hollow cylinder (a valid solid: no folded cells drawn)
    p = tmp_path / "cylinder.json"
    bsolid.save(p, paper.hollow_cylinder_step(4), name="hollow cylinder")
    before = p.read_bytes()
    with serving(EditSession(p)) as (srv, url):
        page.goto(url)
        wait_ready(page)
        page.evaluate("bsolidView.selectIndices([[2, 4, 0]])")
        page.wait_for_timeout(300)
        assert "1" in page.locator("[data-testid='selection']").inner_text()
        _shot(page, "editor-select")
        img0 = pixels(page)
        seq0 = _seq(page)
        _drag_gizmo(page, 12, 6, -8)
        _wait_seq_above(page, seq0)
        page.wait_for_timeout(500)
        _shot(page, "editor-drag")
        assert np.mean(np.abs(pixels(page) - img0)) > 0.002, "the boundary did not move"
        assert srv.session.dirty and len(srv.session.undo_steps) == 1
        assert page.locator("[data-testid='dirty']").is_visible()
        page.locator("[data-testid='save']").click()
        _wait(page, lambda: not page.title().startswith("* "), what="the saved marker")
        assert not srv.session.dirty
        assert page.problems == []
    moved = io.load(p).control_points[2, 4, 0]
    assert not np.array_equal(moved, paper.hollow_cylinder_step(4).control_points[2, 4, 0])
    changed = changed_numbers(before, p.read_bytes())
    # the moved point's coordinates only (a screen-plane drag may leave one of them)
    assert changed and changed <= {("items", 0, "control_points", 2, 4, 0, c) for c in range(3)}, changed


def test_a_weight_typed_undo_and_an_invalid_weight(page, tmp_path):
    p = tmp_path / "first.json"
    bsolid.save(p, paper.first_example(), name="first")
    before = p.read_bytes()
    ses = EditSession(p)
    s0 = ses.spline
    with serving(ses) as (srv, url):
        page.goto(url)
        wait_ready(page)
        page.evaluate("bsolidView.selectIndices([[2, 2, 2]])")
        seq = _seq(page)
        page.locator("[data-testid='weight-value']").fill("4")
        page.locator("[data-testid='weight-apply']").click()
        _wait_seq_above(page, seq)
        _shot(page, "editor-weight")
        assert srv.session.spline.rational and srv.session.spline.weights[2, 2, 2] == 4.0
        # an invalid weight: the page shows the error and nothing changes
        s1 = srv.session.spline
        page.locator("[data-testid='weight-value']").fill("-1")
        page.locator("[data-testid='weight-apply']").click()
        err = page.locator("[data-testid='edit-error']")
        err.wait_for(state="visible", timeout=10000)
        assert "weight" in err.inner_text().lower()
        assert srv.session.spline is s1
        seq = _seq(page)
        page.locator("[data-testid='undo']").click()
        _wait_seq_above(page, seq)
        assert srv.session.spline is s0  # the exact previous model
        assert [m for m in page.problems if "weights" not in m] == []
    assert p.read_bytes() == before  # never saved: the file is unchanged


def test_save_refuses_when_the_file_changed_on_disk(page, tmp_path):
    p = tmp_path / "nurbs.json"
    bsolid.save(p, paper.nurbs_example(), name="nurbs")
    with serving(EditSession(p)) as (srv, url):
        page.goto(url)
        wait_ready(page)
        page.evaluate("bsolidView.selectIndices([[0, 0, 0]])")
        seq = _seq(page)
        page.locator("[data-testid='weight-value']").fill("2")
        page.locator("[data-testid='weight-apply']").click()
        _wait_seq_above(page, seq)
        other = p.read_bytes().replace(b'"nurbs"', b'"theirs"')
        p.write_bytes(other)  # someone else saved meanwhile
        page.locator("[data-testid='save']").click()
        err = page.locator("[data-testid='edit-error']")
        err.wait_for(state="visible", timeout=10000)
        assert "changed on disk" in err.inner_text()
        assert srv.session.dirty
    assert p.read_bytes() == other


def test_the_editing_widget_in_the_browser_harness(page, tmp_path):
    """anywidget's side played by the page (the module from a blob URL, a
    stand-in model) and the kernel's by the real widget object: a weight set
    in the cell updates widget.spline and calls the user's observer."""
    import base64

    pytest.importorskip("anywidget")
    from bsolid import viewer

    w = bsolid.widget(paper.first_example(), edit=True)
    outbox = []
    w.send = lambda content, buffers=None: outbox.append((content, [base64.b64encode(bytes(b)).decode() for b in (buffers or [])]))
    volumes = []
    w.observe(lambda change: volumes.append(change["new"].volume()), names="spline")

    def kernel(msg):
        outbox.clear()
        w._on_edit(w, msg, [])
        return list(outbox)

    page.expose_function("kernel", kernel)
    data = base64.b64encode(w._data).decode()
    src = base64.b64encode(viewer.bundle().encode()).decode()
    html = f"""<!DOCTYPE html><html><body style="margin:0"><div id="w" style="width:1000px;height:600px"></div>
<script type="module">
const dec = (b64) => Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
const code = new TextDecoder().decode(dec("{src}"));
const mod = await import(URL.createObjectURL(new Blob([code], {{ type: "text/javascript" }})));
const handlers = {{}};
const model = {{
  get: (k) => (k === "_data" ? new DataView(dec("{data}").buffer) : k === "_edit" ? true : undefined),
  on: (name, cb) => {{ (handlers[name] ||= []).push(cb); }}, off: () => {{}},
  send: async (msg) => {{
    for (const [content, bufs] of await window.kernel(msg))
      for (const cb of handlers["msg:custom"] || []) cb(content, bufs.map((b) => new DataView(dec(b).buffer)));
  }},
}};
globalThis.bsolidView = await mod.default.render({{ model, el: document.getElementById("w") }});
</script></body></html>"""
    path = tmp_path / "widget-edit.html"
    path.write_text(html)
    page.goto(path.as_uri())
    wait_ready(page)
    page.locator("[data-testid='edit-panel']").wait_for(state="visible", timeout=10000)
    s0 = w.spline
    # select a point by clicking the lattice is what a user does; the test hook picks it
    el = page.locator("[data-bsolid-ready]").first
    _wait(page, lambda: el.get_attribute("data-bsolid-geometry-seq") is not None, what="the hello reply")
    page.evaluate("document.getElementById('w').bsolidView.selectIndices([[2, 2, 2]])")
    assert "(2,2,2)" in page.locator("[data-testid='selection']").inner_text().replace(" ", "")
    page.locator("[data-testid='weight-value']").fill("3")
    page.locator("[data-testid='weight-apply']").click()
    _wait(page, lambda: w.spline is not s0, what="the edit in the kernel")
    assert w.spline.weights[2, 2, 2] == 3.0 and len(volumes) == 1
    assert page.problems == []


def test_live_ffd_the_mesh_follows_a_dragged_lattice_point_and_exports(page, tmp_path):
    """bsolid edit lattice.json --mesh ball.vtu (issue 14, requirement 7):
    dragging a lattice point deforms the embedded mesh live; Export mesh
    writes it deformed, equal to the FFD of the saved lattice."""
    trimesh = pytest.importorskip("trimesh")
    from bsolid import ffd

    ball = trimesh.creation.icosphere(3)
    mesh_path = tmp_path / "ball.vtu"
    ffd.write_mesh(mesh_path, bsolid.TriangleMesh(ball.vertices, ball.faces))
    lat_path = tmp_path / "lattice.json"
    ffd.save(lat_path, ffd.FFD.around(np.asarray(ball.vertices), shape=(4, 4, 4), degree=2, padding=0.1))
    with serving(EditSession(lat_path, mesh=mesh_path)) as (srv, url):
        page.goto(url)
        wait_ready(page)
        assert page.locator("[data-testid='export-mesh']").is_visible()
        page.evaluate("bsolidView.selectIndices([[3, 3, 3]])")
        page.wait_for_timeout(300)
        img0 = pixels(page)
        seq0 = _seq(page)
        _drag_gizmo(page, 10, 8, -6)
        _wait_seq_above(page, seq0)
        page.wait_for_timeout(500)
        _shot(page, "editor-ffd")
        assert np.mean(np.abs(pixels(page) - img0)) > 0.002, "the mesh and lattice did not move"
        page.locator("[data-testid='export-mesh']").click()
        page.locator("[data-testid='export-mesh-name']").fill("ball-bent.vtu")
        page.locator("[data-testid='export-mesh-ok']").click()
        _wait(page, lambda: (tmp_path / "ball-bent.vtu").exists(), what="the exported mesh")
        page.locator("[data-testid='save']").click()
        _wait(page, lambda: not srv.session.dirty, what="the saved lattice")
        assert page.problems == []
    bent = ffd.read_mesh(tmp_path / "ball-bent.vtu")
    want = ffd.load(lat_path, np.asarray(ball.vertices)).deform()
    assert np.max(np.abs(bent.points - want)) < 1e-12
    assert np.max(np.abs(bent.points - ball.vertices)) > 1e-3
