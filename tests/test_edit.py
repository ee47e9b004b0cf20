"""The editor's model side and its server (docs/edit-protocol.md): every
edit through the API's constructors, refusals that change nothing, exact
undo, safe saving, the edit channel's checks, a bounded load test."""

from __future__ import annotations

import asyncio
import json
import os
import signal
import struct
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import bsolid
from bsolid import io, paper, shapes
from bsolid.viewer.edit import MAX_MESSAGE_BYTES, EditError, EditSession
from bsolid.viewer.geometry import decode
from json_numbers import changed_numbers


@pytest.fixture
def model(tmp_path):
    p = tmp_path / "model.json"
    bsolid.save(p, {"ring": paper.ring_solid(), "nurbs": paper.nurbs_example(), "curve": paper.curve_3d()})
    return p


def test_a_move_saved_changes_that_point_only_and_every_other_number_comes_back_bit_for_bit(model):
    before = model.read_bytes()
    ed = EditSession(model, item="nurbs")
    ed.apply({"seq": 1, "op": "move", "indices": [[1, 2, 3]], "by": [0.0, 0.125, -0.3], "final": False})
    ed.apply({"seq": 2, "op": "move", "indices": [[1, 2, 3]], "by": [0.0, 0.25, -0.5], "final": True})
    assert ed.dirty and len(ed.undo_steps) == 1  # a drag is one undo step
    ed.apply({"seq": 3, "op": "save"})
    assert not ed.dirty
    changed = changed_numbers(before, model.read_bytes())
    # the moved point's y and z in the nurbs entry (the second), nothing else
    assert changed == {("items", 1, "control_points", 1, 2, 3, 1), ("items", 1, "control_points", 1, 2, 3, 2)}, changed
    s = io.load_model(model)[1].spline
    want = paper.nurbs_example().control_points[1, 2, 3] + [0.0, 0.25, -0.5]
    assert np.array_equal(s.control_points[1, 2, 3], want)
    assert [e.name for e in io.load_model(model)] == ["ring", "nurbs", "curve"]


def test_weights_knots_degree_and_exact_undo():
    s0 = paper.first_example()
    ed = EditSession(s0)
    assert not s0.rational
    ed.apply({"seq": 1, "op": "weight", "indices": [[2, 2, 2], [0, 0, 0]], "value": 3.0})
    assert ed.spline.rational and ed.spline.weights[2, 2, 2] == 3.0 and ed.spline.weights[1, 1, 1] == 1.0
    s1 = ed.spline
    ed.apply({"seq": 2, "op": "insert_knot", "direction": "v", "value": 0.3})
    ed.apply({"seq": 3, "op": "elevate_degree", "direction": "w"})
    s3 = ed.spline
    assert s3.control_points.shape[:-1] == (5, 6, 8) and s3.degree == (2, 2, 3)  # one point more per span of w
    t = np.random.default_rng(0).random((200, 3))
    assert np.max(np.abs(s3.evaluate(t) - s1.evaluate(t))) < 1e-13  # exact: the shape does not move
    ed.apply({"seq": 4, "op": "undo"})
    ed.apply({"seq": 5, "op": "undo"})
    assert ed.spline is s1  # the previous model itself
    ed.apply({"seq": 6, "op": "undo"})
    assert ed.spline is s0
    ed.apply({"seq": 7, "op": "redo"})
    assert ed.spline is s1
    ed.apply({"seq": 8, "op": "redo"})
    ed.apply({"seq": 9, "op": "redo"})
    assert ed.spline is s3
    with pytest.raises(EditError, match="nothing to redo"):
        ed.apply({"seq": 10, "op": "redo"})
    assert ed.spline is s3


@pytest.mark.parametrize("msg, match", [
    ({"seq": 1, "op": "weight", "indices": [[1, 1, 1]], "value": float("nan")}, "weights"),
    ({"seq": 1, "op": "weight", "indices": [[1, 1, 1]], "value": float("inf")}, "weights"),
    ({"seq": 1, "op": "weight", "indices": [[1, 1, 1]], "value": 0.0}, "weights"),
    ({"seq": 1, "op": "weight", "indices": [[1, 1, 1]], "value": -2.0}, "weights"),
    ({"seq": 1, "op": "weight", "indices": [[1, 1, 1]], "value": "2"}, "value must be a number"),
    ({"seq": 1, "op": "move", "indices": [[5, 0, 0]], "by": [0, 0, 1]}, r"out of range for a net of shape \(5, 5, 5\)"),
    ({"seq": 1, "op": "move", "indices": [[-1, 0, 0]], "by": [0, 0, 1]}, "out of range"),
    ({"seq": 1, "op": "move", "indices": [[1, 0]], "by": [0, 0, 1]}, "three integers"),
    ({"seq": 1, "op": "move", "indices": [[True, 0, 0]], "by": [0, 0, 1]}, "three integers"),
    ({"seq": 1, "op": "move", "indices": [[1, 0, 0]], "by": [0, float("nan"), 1]}, "by must be finite"),
    ({"seq": 1, "op": "move", "indices": [[1, 0, 0]], "by": [0, 1]}, "by must be three numbers"),
    ({"seq": 1, "op": "set", "indices": [[1, 0, 0], [2, 0, 0]], "position": [0, 1, 2]}, "list of one"),
    ({"seq": 1, "op": "insert_knot", "direction": "u", "value": 2.0}, "u"),
    ({"seq": 1, "op": "insert_knot", "direction": "x", "value": 0.5}, "direction must be"),
    ({"seq": 1, "op": "drop_table"}, "op must be one of"),
    ({"op": "undo"}, "seq must be"),
    ({"seq": -1, "op": "undo"}, "seq must be"),
    ([1, 2], "must be a JSON object"),
    ({"seq": 1, "op": "undo"}, "nothing to undo"),
    ({"seq": 1, "op": "save"}, "came from memory"),
])
def test_refused_messages_change_nothing(msg, match):
    s0 = paper.nurbs_example()
    ed = EditSession(s0)
    with pytest.raises(EditError, match=match):
        ed.apply(msg)
    assert ed.spline is s0 and not ed.dirty and ed.undo_steps == []


def test_save_refuses_a_file_changed_on_disk_and_save_as_writes_a_new_one(model):
    ed = EditSession(model, item="ring")
    ed.apply({"seq": 1, "op": "set", "indices": [[0, 0, 0]], "position": [1.0, 2.0, 3.0]})
    other = model.read_bytes().replace(b'"ring"', b'"RING"')
    model.write_bytes(other)  # someone else's work
    with pytest.raises(EditError, match="changed on disk since it was loaded"):
        ed.apply({"seq": 2, "op": "save"})
    assert model.read_bytes() == other and ed.dirty
    for bad in ["../x.json", "/tmp/x.json", "x.txt", ".json", ".hidden.json", "a/b.json", "model.json"]:
        with pytest.raises(EditError):
            ed.apply({"seq": 3, "op": "save_as", "name": bad})
    ed.apply({"seq": 4, "op": "save_as", "name": "mine.json"})
    assert sorted(os.listdir(model.parent)) == ["mine.json", "model.json"]
    assert np.array_equal(io.load_model(model.parent / "mine.json")[0].spline.control_points[0, 0, 0], [1.0, 2.0, 3.0])
    assert model.read_bytes() == other
    ed.apply({"seq": 5, "op": "move", "indices": [[0, 0, 0]], "by": [1.0, 0.0, 0.0]})
    ed.apply({"seq": 6, "op": "save"})  # now the new file is the one saved
    assert io.load_model(model.parent / "mine.json")[0].spline.control_points[0, 0, 0][0] == 2.0


def test_a_folding_edit_is_allowed_with_a_warning():
    ed = EditSession(shapes.box((1.0, 1.0, 1.0)).elevate_degree(u=1, v=1, w=1))
    assert ed.warning is None
    st = ed.apply({"seq": 1, "op": "move", "indices": [[1, 1, 1]], "by": [5.0, 5.0, 5.0]})
    assert st["folded"] > 0 and st["warning"].startswith("this edit folds the solid")
    m, a = decode(ed.blob())
    assert "folded" in [i["type"] for i in m["items"]]
    assert m["edit"]["shape"] == [3, 3, 3] and a[m["edit"]["points"]].dtype == np.float64


def test_a_save_killed_midway_leaves_the_old_file_and_no_temporary_file(model, tmp_path):
    before = model.read_bytes()
    marker = tmp_path / "writing"
    child = textwrap.dedent(f"""
        import os, time
        real = os.write
        def slow(fd, data):
            n = real(fd, bytes(data[:100]))
            open({str(marker)!r}, "w").close()
            time.sleep(60)
            return n
        from bsolid.viewer.edit import EditSession
        ed = EditSession({str(model)!r}, item="nurbs")
        ed.apply({{"seq": 1, "op": "move", "indices": [[0, 0, 0]], "by": [1.0, 0.0, 0.0]}})
        os.write = slow
        ed.apply({{"seq": 2, "op": "save"}})
    """)
    proc = subprocess.Popen([sys.executable, "-c", child])
    try:
        for _ in range(600):
            if marker.exists() or proc.poll() is not None:
                break
            time.sleep(0.05)
        assert marker.exists(), "the save did not start"
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    finally:
        proc.kill()
    assert model.read_bytes() == before
    assert sorted(os.listdir(model.parent)) == sorted(["model.json", "writing"])


# ----- the server -------------------------------------------------------------------------------


def _run(coro):
    """Run a coroutine on its own loop in a thread: the browser tests'
    Playwright keeps a loop running in the main thread for the session."""
    import threading

    out = {}

    def main():
        try:
            out["value"] = asyncio.run(coro)
        except BaseException as exc:  # noqa: BLE001 - re-raised in the test's thread
            out["error"] = exc

    t = threading.Thread(target=main)
    t.start()
    t.join()
    if "error" in out:
        raise out["error"]
    return out["value"]


async def _with_server(session, body):
    from bsolid.viewer.server import EditServer

    srv = EditServer(session)
    url = await srv.start()
    try:
        return await body(srv, url)
    finally:
        await srv.stop()


def test_the_edit_channel_checks_token_origin_and_size(model):
    import aiohttp

    ed = EditSession(model, item="nurbs")
    s0 = ed.spline

    async def body(srv, url):
        ws_url = url.replace("http://", "ws://") + "ws"
        origin = f"http://127.0.0.1:{srv.port}"
        async with aiohttp.ClientSession() as http:
            for bad_url, headers in [
                (ws_url.replace(srv.token, "x" * len(srv.token)), {"Origin": origin}),  # no token
                (ws_url, {"Origin": "http://evil.example"}),  # a foreign page
                (ws_url, {}),  # no Origin at all
            ]:
                with pytest.raises(aiohttp.WSServerHandshakeError) as e:
                    await http.ws_connect(bad_url, headers=headers)
                assert e.value.status == 403
            async with http.ws_connect(ws_url, headers={"Origin": origin}, max_msg_size=0) as ws:
                await ws.send_str(json.dumps({"seq": 1, "op": "hello"}))
                geo = await ws.receive()
                assert geo.type == aiohttp.WSMsgType.BINARY and struct.unpack("<I", geo.data[:4])[0] == 1
                assert decode(geo.data[4:])[0]["edit"]["shape"] == [5, 5, 5]
                state = json.loads((await ws.receive()).data)
                assert state["type"] == "state" and state["dirty"] is False
                await ws.send_str(json.dumps({"seq": 2, "op": "weight", "indices": [[0, 0, 0]], "value": -1}))
                err = json.loads((await ws.receive()).data)
                assert err["type"] == "error" and err["seq"] == 2 and "weights" in err["message"]
                await ws.send_str("{not json")
                assert json.loads((await ws.receive()).data)["type"] == "error"
                try:  # the server closes the socket (1009) while the message is still arriving
                    await ws.send_str(json.dumps({"seq": 3, "op": "move", "indices": [[0, 0, 0]], "by": [0, 0, 1]}) + " " * MAX_MESSAGE_BYTES)
                    closed = await ws.receive()
                    assert closed.type in (aiohttp.WSMsgType.CLOSE, aiohttp.WSMsgType.CLOSED, aiohttp.WSMsgType.CLOSING)
                except (ConnectionError, aiohttp.ClientError):
                    pass
        return True

    assert _run(_with_server(ed, body))
    assert ed.spline is s0 and not ed.dirty


def test_2000_edits_in_a_row_all_applied_in_order_with_flat_memory(tmp_path):
    """A bounded load test over loopback: a server process, a script of 2000
    edits; the last position is the sum of all moves, and the server's
    resident memory is read from /proc (reported with -s)."""
    import aiohttp

    p = tmp_path / "box.json"
    bsolid.save(p, shapes.box((1.0, 1.0, 1.0)), name="box")
    proc = subprocess.Popen([sys.executable, "-m", "bsolid.cli", "edit", str(p), "--no-browser"], stdout=subprocess.PIPE, text=True)

    def rss():
        with open(f"/proc/{proc.pid}/status") as f:
            return next(int(line.split()[1]) for line in f if line.startswith("VmRSS")) * 1024

    try:
        url = proc.stdout.readline().split(" at ", 1)[1].strip()
        port = int(url.split(":")[2].split("/")[0])

        async def script():
            async with aiohttp.ClientSession() as http:
                async with http.ws_connect(url.replace("http://", "ws://") + "ws", headers={"Origin": f"http://127.0.0.1:{port}"},
                                           max_msg_size=0) as ws:
                    mem = {}
                    for k in range(1, 2001):
                        await ws.send_str(json.dumps({"seq": k, "op": "move", "indices": [[1, 1, 1]], "by": [0.001, 0.0, 0.0]}))
                        geo = await ws.receive()
                        assert struct.unpack("<I", geo.data[:4])[0] == k  # in order
                        state = json.loads((await ws.receive()).data)
                        assert state["seq"] == k
                        if k in (500, 1000, 2000):
                            mem[k] = rss()
                    await ws.send_str(json.dumps({"seq": 2001, "op": "save"}))
                    while json.loads((await ws.receive()).data)["type"] != "saved":
                        pass
                    return mem

        mem = _run(script())
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(20)
    x = io.load(p).control_points[1, 1, 1][0]
    want = 1.0
    for _ in range(2000):
        want += 0.001
    assert x == want  # every move applied, in order, each from the exact previous point
    print(f"server RSS after 500, 1000, 2000 edits: {', '.join(f'{v / 1e6:.1f} MB' for v in mem.values())}")
    assert mem[2000] - mem[1000] < 16e6, mem  # flat once the undo history is full


def test_the_editing_widget_applies_edits_and_calls_back():
    pytest.importorskip("anywidget")
    s0 = paper.nurbs_example()
    w = bsolid.widget(s0, edit=True)
    sent = []
    w.send = lambda content, buffers=None: sent.append((content, buffers))
    seen = []
    w.observe(lambda change: seen.append(change["new"].volume()), names="spline")
    w._on_edit(w, {"seq": 1, "op": "weight", "indices": [[2, 2, 2]], "value": 2.0}, [])
    assert w.spline is not s0 and w.spline.weights[2, 2, 2] == 2.0 and len(seen) == 1
    geo, state = sent[0], sent[1]
    assert geo[0] == {"type": "geometry", "seq": 1} and decode(geo[1][0])[0]["edit"]["shape"] == [5, 5, 5]
    assert state[0]["dirty"] is True
    w._on_edit(w, {"seq": 2, "op": "weight", "indices": [[2, 2, 2]], "value": float("nan")}, [])
    assert sent[-1][0]["type"] == "error" and w.spline.weights[2, 2, 2] == 2.0 and len(seen) == 1
    w.spline = shapes.torus()  # assigning replaces the model and redraws
    assert decode(w._data)[0]["edit"]["shape"] == list(shapes.torus().control_points.shape[:-1])
    with pytest.raises(TypeError, match="edits a BSplineSolid"):
        bsolid.widget(paper.curve_3d(), edit=True)


def _lattice_and_mesh(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    from bsolid import ffd

    ball = trimesh.creation.icosphere(2)
    mesh_path = tmp_path / "ball.vtu"
    ffd.write_mesh(mesh_path, bsolid.TriangleMesh(ball.vertices, ball.faces))
    f = ffd.FFD.around(np.asarray(ball.vertices), shape=(4, 4, 4), degree=2, padding=0.1)
    lat_path = tmp_path / "lattice.json"
    ffd.save(lat_path, f)
    return f, lat_path, mesh_path


def test_an_embedded_mesh_follows_the_lattice_and_exports_deformed(tmp_path):
    from bsolid import ffd

    f, lat_path, mesh_path = _lattice_and_mesh(tmp_path)
    ed = EditSession(lat_path, mesh=mesh_path)
    assert ed.state(0)["mesh"] == "ball.vtu" and ed.name == "lattice"
    assert np.max(np.abs(ed.deformed_mesh().points - f.points)) < 1e-12 * 2.4  # the undeformed lattice: identity
    ed.apply({"seq": 1, "op": "move", "indices": [[3, 1, 2]], "by": [0.4, 0.0, 0.1]})
    ed.apply({"seq": 2, "op": "insert_knot", "direction": "u", "value": 0.3})  # exact: the mesh does not move
    want = f.moved(index=(3, 1, 2), by=(0.4, 0.0, 0.1)).deform()
    assert np.max(np.abs(ed.deformed_mesh().points - want)) < 1e-12
    m, _ = decode(ed.blob())
    assert [i["type"] for i in m["items"]][-1] == "trimesh"
    ed.apply({"seq": 3, "op": "export_mesh", "name": "ball-bent.vtu"})
    out = ffd.read_mesh(tmp_path / "ball-bent.vtu")
    assert np.max(np.abs(out.points - want)) < 1e-12 and np.array_equal(out.cells, ffd.read_mesh(mesh_path).cells)
    for bad in ["ball-bent.vtu", "ball.vtu", "lattice.json", "../x.stl", "x.json", ".stl"]:
        with pytest.raises(EditError):
            ed.apply({"seq": 4, "op": "export_mesh", "name": bad})
    assert sorted(os.listdir(tmp_path)) == ["ball-bent.vtu", "ball.vtu", "lattice.json"]
    with pytest.raises(EditError, match="no mesh is embedded"):
        EditSession(lat_path).apply({"seq": 1, "op": "export_mesh", "name": "x.stl"})
