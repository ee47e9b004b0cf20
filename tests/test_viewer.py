"""The viewer's Python side: the scene's blob, the HTML file, the widget and
the notebook display, the server and ``bsolid view`` (the browser tests are
in tests/browser)."""

from __future__ import annotations

import gzip
import json
import os
import signal
import socket
import subprocess
import sys
import urllib.request

import numpy as np
import pytest

import bsolid
from bsolid import paper, plot, shapes, viewer
from bsolid.viewer import geometry
from bsolid.viewer.geometry import decode, encode


def test_geometry_travels_as_typed_arrays_not_json_numbers():
    s = paper.nurbs_example()
    blob = encode(plot.Scene().add(plot.Lattice(s)).add(s, field="det_J"), compress=False)
    assert blob[:4] == b"BSV1"
    n = int.from_bytes(blob[8:12], "little")
    manifest, arrays = decode(blob)
    assert n < 0.02 * len(blob), "the manifest carries more than names, styles and offsets"
    assert {a.dtype.name for a in arrays} <= {"float32", "uint32", "uint8"}
    solid = manifest["items"][1]
    mesh = solid["parts"][0]
    P, N, T = arrays[mesh["positions"]], arrays[mesh["normals"]], arrays[mesh["indices"]]
    assert P.shape[1] == 3 and N.shape == P.shape and T.shape[1] == 3 and T.max() < len(P)
    assert np.allclose(np.linalg.norm(N, axis=1), 1.0, atol=1e-6)
    # the positions are the solid at the vertices' parameters, to float32
    U = arrays[mesh["params"]].astype(float)
    assert np.max(np.abs(s.evaluate(U) - P)) < 1e-5 * np.ptp(P)
    # det J at the vertices, and the volume grid with its own field values
    assert np.allclose(arrays[mesh["values"]], s.jacobian_determinant(U), rtol=1e-5, atol=1e-5)
    vol = solid["volume"]
    assert np.prod(vol["shape"]) == len(arrays[vol["positions"]]) == len(arrays[vol["values"]])
    assert manifest["fields"][0]["name"] == "det J" and arrays[manifest["fields"][0]["lut"]].shape == (256, 3)
    # the lattice in the paper's colours: blue u, green v, red w, grey points
    colors = [p["color"] for p in manifest["items"][0]["parts"]]
    assert colors == [[0, 0, 1.0], [0, 0.501961, 0], [1.0, 0, 0], [0.5, 0.5, 0.5]]


def test_the_same_scene_gives_the_same_bytes():
    sc = plot.Scene().add(shapes.torus(2.0, 1.0))
    assert encode(sc) == encode(sc)
    assert gzip.decompress(encode(sc)) == encode(sc, compress=False)


@pytest.mark.parametrize("name", [n for n, _, _ in paper.FIGURES if not n.startswith("fig1")])
def test_the_papers_figures_make_html_files_under_2_mb(tmp_path, name):
    path = viewer.save_html(tmp_path / f"{name}.html", paper.figure(name))
    size = os.path.getsize(path)
    assert size < 2 * 1024 * 1024, f"{name}.html is {size} bytes"
    text = open(path, encoding="utf-8").read()
    # self-contained: no URL to fetch anything from
    assert "http://" not in text.split("<script", 1)[0] and "src=" not in text.split('id="bsolid-data"')[0]


def test_a_view_too_large_for_a_browser_is_refused_before_sampling(monkeypatch):
    s = shapes.box((1.0, 1.0, 1.0))

    def refuse(*a, **k):
        raise AssertionError("sampled before the size check")

    monkeypatch.setattr(geometry._shell, "solid_shell", refuse)
    # six faces of 1999 x 1999 quads, two triangles each
    with pytest.raises(ValueError, match=r"would hold 47,952,012 triangles.*lower plot_points"):
        encode(plot.Scene().add(s, plot_points=2000))


def test_field_errors_name_the_rule():
    s = paper.first_example()
    with pytest.raises(ValueError, match="field must be 'det_J' or a callable"):
        plot.Scene().add(s, field="temperature")
    with pytest.raises(TypeError, match="field must be"):
        plot.Scene().add(s, field=3)
    with pytest.raises(ValueError, match="one value per point"):
        encode(plot.Scene().add(s, field=lambda x: x))
    with pytest.raises(ValueError, match="colormap must be a matplotlib colormap"):
        plot.Scene().add(s, field="det_J", colormap="nope")
    m = bsolid.make_mesh(paper.sample(paper.ring_surface(), paper.RING_SURFACE_PLOT_POINTS))
    with pytest.raises(ValueError, match="one value per mesh point"):
        encode(plot.Scene().add(m, field=np.zeros(3)))
    # a user's array of point values on a mesh is a field
    manifest, arrays = decode(encode(plot.Scene().add(m, field=np.arange(len(m.points), dtype=float))))
    assert manifest["fields"][0]["range"] == [0.0, len(m.points) - 1.0]


def test_a_callable_field_is_evaluated_at_the_vertices():
    s = shapes.sphere(1.0)
    manifest, arrays = decode(encode(plot.Scene().add(s, field=lambda x: x[:, 2])))
    part = manifest["items"][0]["parts"][0]
    assert np.allclose(arrays[part["values"]], arrays[part["positions"]][:, 2], atol=1e-6)
    assert manifest["fields"][0]["name"] == "field"  # a lambda has no name to show

    def height(x):
        return x[:, 2]

    manifest, _ = decode(encode(plot.Scene().add(s, field=height)))
    assert manifest["fields"][0]["name"] == "height"


def test_scene_save_html_is_atomic_and_refuses_picture_options(tmp_path):
    sc = plot.Scene().add(shapes.torus(2.0, 1.0))
    p = sc.save(tmp_path / "t.html")
    assert open(p, encoding="utf-8").read().startswith("<!DOCTYPE html>")
    assert sorted(os.listdir(tmp_path)) == ["t.html"]
    with pytest.raises(ValueError, match="neither dpi nor backend"):
        sc.save(tmp_path / "u.html", dpi=200)
    assert sorted(os.listdir(tmp_path)) == ["t.html"]


def test_notebooks_get_a_png_where_no_kernel_runs():
    for obj in [shapes.torus(2.0, 1.0), paper.curve_3d(), bsolid.make_mesh(paper.sample(paper.ring_surface(), (9, 3))),
                plot.Scene().add(paper.first_example())]:
        b = obj._repr_mimebundle_()
        assert b["image/png"][:8] == b"\x89PNG\r\n\x1a\n"
        assert b["text/plain"] == repr(obj)
        assert "application/vnd.jupyter.widget-view+json" not in b


def test_the_widget_holds_the_scene_as_bytes():
    pytest.importorskip("anywidget")
    s = paper.first_example()
    w = bsolid.widget(s, view_point=paper.VIEW_POINT)
    manifest, _ = decode(w._data)
    assert manifest["scene"]["view_point"] == list(paper.VIEW_POINT)
    assert w._esm == viewer.bundle()
    w.scene = plot.Scene().add(shapes.torus(2.0, 1.0))
    assert decode(w._data)[0]["items"][0]["type"] == "solid"
    with pytest.raises(TypeError, match="scene options"):
        bsolid.widget(plot.Scene().add(s), boxed=False)


# ----- the server and the command line ----------------------------------------------------------


def _bsolid(*args):
    return [sys.executable, "-m", "bsolid.cli", *args]


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    p = tmp_path_factory.mktemp("m") / "torus.json"
    bsolid.save(p, shapes.torus(2.0, 1.0), name="torus")
    return p


def test_bsolid_view_serves_until_ctrl_c(model):
    proc = subprocess.Popen(_bsolid("view", str(model), "--no-browser"), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        assert line.startswith("bsolid view: 'torus' at http://127.0.0.1:"), line
        url = line.split(" at ", 1)[1].strip()
        page = urllib.request.urlopen(url, timeout=10).read().decode()
        assert "bsolid-viewer.js" in page
        blob = urllib.request.urlopen(url + "model.bsv", timeout=10).read()
        assert decode(blob)[0]["items"][0]["name"] == "torus"
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=10)
        assert proc.returncode == 0, err
        assert "stopped" in out
    finally:
        proc.kill()
        proc.wait()


def _fails(args, match, tmp_path=None):
    r = subprocess.run(_bsolid(*args), capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and match in lines[0], r.stderr
    return r


def test_bsolid_view_bad_input_is_one_line_and_exit_2(model, tmp_path):
    _fails(["view", str(model), "--no-browser", "--host", "10.1.2.3"], "--allow-remote")
    _fails(["view", str(model), "--no-browser", "--item", "nope"], "no item 'nope'")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    _fails(["view", str(bad), "--no-browser"], "bad.json")
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        sock.listen()
        port = sock.getsockname()[1]
        _fails(["view", str(model), "--no-browser", "--port", str(port)], f"cannot listen on 127.0.0.1:{port}")
    assert sorted(os.listdir(tmp_path)) == ["bad.json"]


def test_bsolid_render_writes_an_interactive_html_file(model, tmp_path):
    out = tmp_path / "torus.html"
    r = subprocess.run(_bsolid("render", str(model), "-o", str(out), "--lattice", "--field", "det_J"), capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    text = out.read_text(encoding="utf-8")
    import base64
    import re

    data = re.search(r'id="bsolid-data">([^<]*)<', text).group(1)
    manifest, _ = decode(base64.b64decode(data))
    assert [i["type"] for i in manifest["items"]] == ["lattice", "solid"]
    assert manifest["fields"][0]["name"] == "det J"


def test_a_remote_host_needs_allow_remote():
    from bsolid.viewer.server import ViewServer, check_host

    assert check_host("127.0.0.1") == "127.0.0.1" and check_host("localhost") == "127.0.0.1"
    with pytest.raises(ValueError, match="not the loopback address"):
        ViewServer.of(shapes.torus(), host="192.168.1.5")
    assert check_host("192.168.1.5", allow_remote=True) == "192.168.1.5"
    with pytest.raises(ValueError, match="port must be from 0 to 65535"):
        ViewServer.of(shapes.torus(), port=70000)
