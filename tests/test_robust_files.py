"""Files, hostile or careless (issue 10): only regular files are read and never
more than the size limit; saving keeps what the user had (a symlink, the
permission bits, the file-level metadata) and cleans up after a killed save;
the peers' readers check every count against the data; exports refuse what
their format cannot hold and warn when float32 loses the geometry."""

import dataclasses
import json
import os
import signal
import stat
import subprocess
import sys
import textwrap
import time
import warnings

import numpy as np
import pytest

import bsolid
from bsolid import _files, io, shapes

POSIX = os.name == "posix"


def _run(code, timeout=60):
    """Runs ``code`` in a fresh interpreter (with an address-space cap), so that
    a reader that blocks or reads forever fails the test instead of hanging it."""
    pre = "import resource; resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))\n" if POSIX else ""
    try:
        return subprocess.run([sys.executable, "-c", pre + textwrap.dedent(code)], capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        pytest.fail(f"did not finish within {timeout} s (blocked or reading without end)")


# ----- reading: regular files only, the size limit while reading -------------------------

READERS = ["bsolid.load", "bsolid.load_model", "io.read_geomdl", "io.read_splinepy", "io.read_any"]


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
@pytest.mark.parametrize("reader", READERS)
def test_a_device_is_refused_by_name(reader):
    r = _run(f"""
        import bsolid
        from bsolid import io
        try:
            {reader}('/dev/zero')
        except io.FileFormatError as exc:
            print('refused:', exc)
        """)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "refused: /dev/zero: is a character device, not a regular file" in r.stdout


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
@pytest.mark.parametrize("reader", READERS)
def test_a_fifo_is_refused_without_blocking(tmp_path, reader):
    fifo = tmp_path / ("pipe.wl" if reader == "io.read_any" else "pipe.json")
    os.mkfifo(fifo)
    r = _run(f"""
        import bsolid
        from bsolid import io
        try:
            {reader}({str(fifo)!r})
        except io.FileFormatError as exc:
            print('refused:', exc)
        """, timeout=30)
    assert r.returncode == 0, r.stderr[-2000:]
    assert f"refused: {fifo}: is a FIFO (named pipe), not a regular file" in r.stdout


def test_a_directory_is_refused_by_name(tmp_path):
    for reader in (bsolid.load, io.read_geomdl, io.read_splinepy, io.read_any):
        with pytest.raises(io.FileFormatError, match=rf"{tmp_path}: is a directory, not a regular file"):
            reader(tmp_path)


@pytest.mark.skipif(not os.path.exists("/proc/self/status"), reason="needs /proc")
def test_the_size_limit_holds_while_reading(monkeypatch):
    # /proc files are regular files that stat() reports as empty: only a limit
    # applied while reading catches them
    assert os.stat("/proc/self/status").st_size == 0
    monkeypatch.setattr(io, "MAX_FILE_BYTES", 64)
    reads = []
    real = os.read
    monkeypatch.setattr(os, "read", lambda fd, n: reads.append(n) or real(fd, n))
    with pytest.raises(io.FileFormatError, match=r"/proc/self/status: the file has more than 64 bytes, the limit \(io\.MAX_FILE_BYTES\)"):
        bsolid.load("/proc/self/status")
    assert sum(reads) <= 65


def test_a_missing_file_names_the_file(tmp_path):
    with pytest.raises(io.FileFormatError, match=r"nope\.json: cannot be read: No such file"):
        io.read_any(tmp_path / "nope.json")


# ----- saving -----------------------------------------------------------------------------


@pytest.mark.parametrize("empty", [[], {}, ()])
def test_an_empty_model_is_refused_before_writing(tmp_path, empty):
    path = tmp_path / "empty.json"
    with pytest.raises(ValueError, match="a model must hold at least one spline, got none"):
        bsolid.save(path, empty)
    assert not path.exists() and list(tmp_path.iterdir()) == []
    for write in (io.write_geomdl, io.write_splinepy):
        with pytest.raises(ValueError, match="at least one spline, got none"):
            write(path, empty)
    assert list(tmp_path.iterdir()) == []


def test_file_metadata_round_trips(tmp_path):
    path = tmp_path / "m.json"
    meta = {"author": "me", "units": "mm", "n": [1, 2.5], "nested": {"a": None}}
    bsolid.save(path, {"box": shapes.box(), "torus": shapes.torus()}, metadata=meta)
    model = bsolid.load_model(path)
    assert model.metadata == meta
    assert [e.name for e in model] == ["box", "torus"]  # still a sequence of entries
    # a model and its entries are immutable; replace() gives changed copies
    with pytest.raises(TypeError):
        model[0].metadata["colour"] = "red"
    with pytest.raises(dataclasses.FrozenInstanceError):
        model[0].name = "b"
    with pytest.raises(TypeError):
        model.metadata["x"] = 1
    model = io.Model([dataclasses.replace(model[0], metadata={"colour": "red"}), model[1]], model.metadata)
    # load then save keeps everything: names, per-spline and file metadata
    again = tmp_path / "again.json"
    bsolid.save(again, model)
    back = bsolid.load_model(again)
    assert back.metadata == meta and back[0].metadata == {"colour": "red"} and [e.name for e in back] == ["box", "torus"]
    assert back[1].spline == shapes.torus()
    # an explicit metadata argument wins; load still gives splines
    bsolid.save(again, model, metadata={"x": 1})
    assert bsolid.load_model(again).metadata == {"x": 1}
    assert bsolid.load_model(again).splines == [shapes.box(), shapes.torus()]
    # metadata of the wrong type is refused with its place
    doc = json.loads(path.read_text())
    doc["metadata"] = [1, 2]
    path.write_text(json.dumps(doc))
    with pytest.raises(io.FileFormatError, match=r"m\.json: metadata must be an object, got an array"):
        bsolid.load_model(path)


def test_naming_a_single_spline_does_not_change_the_callers_entry(tmp_path):
    e = io.Entry("old", shapes.box())
    bsolid.save(tmp_path / "a.json", [e], name="new")
    assert e.name == "old" and bsolid.load_model(tmp_path / "a.json")[0].name == "new"


@pytest.mark.skipif(not POSIX, reason="POSIX symlinks and permission bits")
def test_saving_through_a_symlink_writes_its_target(tmp_path):
    real_dir = tmp_path / "real"
    real_dir.mkdir()
    target = real_dir / "model.json"
    bsolid.save(target, shapes.box())
    link = tmp_path / "link.json"
    link.symlink_to(os.path.relpath(target, tmp_path))
    chain = tmp_path / "chain.json"
    chain.symlink_to(link)
    bsolid.save(chain, shapes.torus())
    assert chain.is_symlink() and link.is_symlink() and not target.is_symlink()
    assert bsolid.load(target) == shapes.torus()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["chain.json", "link.json", "real"]
    assert [p.name for p in real_dir.iterdir()] == ["model.json"]  # the temporary file was beside the target
    # a dangling link: its target is created
    dangling = tmp_path / "dangling.json"
    dangling.symlink_to(real_dir / "new.json")
    bsolid.save(dangling, shapes.box())
    assert dangling.is_symlink() and bsolid.load(real_dir / "new.json") == shapes.box()


@pytest.mark.skipif(not POSIX, reason="POSIX permission bits")
def test_saving_keeps_the_permission_bits(tmp_path):
    path = tmp_path / "secret.json"
    bsolid.save(path, shapes.box())
    os.chmod(path, 0o600)
    bsolid.save(path, shapes.torus())
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o600
    os.chmod(path, 0o640)
    io.export_mesh(tmp_path / "m.stl", shapes.box())
    os.chmod(tmp_path / "m.stl", 0o604)
    io.export_mesh(tmp_path / "m.stl", shapes.box())
    assert stat.S_IMODE(os.stat(tmp_path / "m.stl").st_mode) == 0o604
    old = os.umask(0o027)
    try:
        bsolid.save(tmp_path / "new.json", shapes.box())
        io.export_mesh(tmp_path / "new.vtu", shapes.box())
    finally:
        os.umask(old)
    assert stat.S_IMODE(os.stat(tmp_path / "new.json").st_mode) == 0o640  # a new file: the umask's default
    assert stat.S_IMODE(os.stat(tmp_path / "new.vtu").st_mode) == 0o640


@pytest.mark.skipif(not POSIX, reason="needs SIGKILL")
def test_a_killed_save_leaves_a_temporary_file_that_the_next_save_removes(tmp_path):
    path = tmp_path / "m.json"
    bsolid.save(path, shapes.box())
    before = path.read_bytes()
    r = _run(f"""
        import os, signal
        import bsolid
        from bsolid import shapes
        os.replace = lambda *a: os.kill(os.getpid(), signal.SIGKILL)  # killed between write and rename
        bsolid.save({str(path)!r}, shapes.torus())
        """)
    assert r.returncode == -signal.SIGKILL
    assert path.read_bytes() == before  # the old file is intact
    left = [p.name for p in tmp_path.iterdir() if p.name != "m.json"]
    assert len(left) == 1 and _files.is_temp_name(left[0], "m.json"), left
    # a fresh temporary file of a live writer and one of another file stay
    live = tmp_path / _files.temp_name("m.json")
    live.write_bytes(b"being written")
    other = tmp_path / _files.temp_name("other.json").replace(str(os.getpid()), "1", 1)
    other.write_bytes(b"")
    bsolid.save(path, shapes.torus())
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["m.json", live.name, other.name])
    # one older than STALE_TEMP_SECONDS goes even when its writer may live
    old = time.time() - _files.STALE_TEMP_SECONDS - 10
    os.utime(live, (old, old))
    bsolid.save(path, shapes.torus())
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["m.json", other.name])
    assert bsolid.load(path) == shapes.torus()


@pytest.mark.skipif(not os.path.exists("/dev/null"), reason="needs /dev/null")
def test_saving_over_a_device_is_refused(tmp_path):
    link = tmp_path / "null.json"
    link.symlink_to("/dev/null")
    with pytest.raises(ValueError, match=r"is a character device, not a regular file"):
        bsolid.save(link, shapes.box())
    assert link.is_symlink()


# ----- the peers' readers: every count and shape against the data ------------------------


def _geomdl_surface():
    pts = np.arange(18, dtype=float).reshape(6, 3)
    return {"shape": {"type": "surface", "count": 1, "data": [{
        "type": "spline", "rational": False, "dimension": 3, "degree_u": 1, "degree_v": 2,
        "knotvector_u": [0, 0, 1, 1], "knotvector_v": [0, 0, 0, 1, 1, 1], "size_u": 2, "size_v": 3,
        "control_points": {"points": pts.tolist()}, "delta": [0.05, 0.05]}]}}


def _splinepy_nurbs():
    return {"Name": "SplineGroup", "NumberOfSplines": 1, "Base64Encoding": False, "SplineList": [{
        "SplineType": "NURBS", "degrees": [1, 2], "knot_vectors": [[0, 0, 1, 1], [0, 0, 0, 1, 1, 1]],
        "control_points": np.arange(12, dtype=float).reshape(6, 2).tolist(), "weights": [[1.0]] * 6,
        "dim": 2, "para_dim": 2}]}


def _edit(make, fn):
    d = make()
    fn(d)
    return d


def _g(fn):
    return _edit(_geomdl_surface, lambda d: fn(d["shape"]["data"][0]))


def _s(fn):
    return _edit(_splinepy_nurbs, lambda d: fn(d["SplineList"][0]))


PEERS = [
    ("geomdl 12 points for 2x3", _g(lambda d: d["control_points"].update(points=np.arange(36.0).reshape(12, 3).tolist())),
     r"shape\.data\[0\]\.control_points\.points has 12 points, but size_u 2 x size_v 3 need 6"),
    ("geomdl string point", _g(lambda d: d["control_points"]["points"][1].__setitem__(0, "1.5")),
     r"shape\.data\[0\]\.control_points\.points\[1\]\[0\] must be a number, got a string"),
    ("geomdl bool coordinate", _g(lambda d: d["control_points"]["points"][1].__setitem__(2, True)),
     r"shape\.data\[0\]\.control_points\.points\[1\]\[2\] must be a number, got a boolean"),
    ("geomdl bool degree", _g(lambda d: d.update(degree_u=True)), r"shape\.data\[0\]\.degree_u must be an integer, got a boolean"),
    ("geomdl string size", _g(lambda d: d.update(size_v="3")), r"shape\.data\[0\]\.size_v must be an integer, got a string"),
    ("geomdl float size", _g(lambda d: d.update(size_v=3.0)), r"shape\.data\[0\]\.size_v must be an integer, got float"),
    ("geomdl string knot", _g(lambda d: d["knotvector_v"].__setitem__(3, "1")), r"shape\.data\[0\]\.knotvector_v\[3\] must be a number, got a string"),
    ("geomdl knot count", _g(lambda d: d["knotvector_v"].pop()), r"shape\.data\[0\]: v-direction has 3 control points and degree 2, so it needs 6 knots, got 5$"),
    ("geomdl ragged", _g(lambda d: d["control_points"]["points"][2].pop()), r"shape\.data\[0\]\.control_points\.points\[2\] has shape \(2,\).*not rectangular"),
    ("geomdl dimension", _g(lambda d: d.update(dimension=2)), r"shape\.data\[0\]\.dimension is 2, but the points have 3 coordinates"),
    ("geomdl weights count", _g(lambda d: d["control_points"].update(weights=[1.0] * 5)),
     r"shape\.data\[0\]\.control_points\.weights has 5 entries, but there are 6 points"),
    ("geomdl bool weight", _g(lambda d: d["control_points"].update(weights=[1.0] * 5 + [False])),
     r"shape\.data\[0\]\.control_points\.weights\[5\] must be a number, got a boolean"),
    ("geomdl rational without weights", _g(lambda d: d.update(rational=True)), r"shape\.data\[0\]\.rational is true, but control_points has no weights"),
    ("geomdl rational type", _g(lambda d: d.update(rational="yes")), r"shape\.data\[0\]\.rational must be true or false, got a string"),
    ("geomdl count", _edit(_geomdl_surface, lambda d: d["shape"].update(count=2)), r"shape\.count is 2, but shape\.data holds 1 spline"),
    ("geomdl no data", _edit(_geomdl_surface, lambda d: d["shape"].update(data=[])), r"shape\.data must hold at least one spline"),
    ("geomdl type", _edit(_geomdl_surface, lambda d: d["shape"].update(type="solid")), r"shape\.type must be 'curve', 'surface' or 'volume', got 'solid'"),
    ("geomdl missing", _g(lambda d: d.pop("size_u")), r"shape\.data\[0\] is missing the field 'size_u'"),
    ("geomdl core rule", _g(lambda d: d.update(knotvector_u=[0, 1, 0.5, 1])), r"shape\.data\[0\]: u-direction knots must be non-decreasing"),
    ("splinepy 12 points", _s(lambda d: d.update(control_points=np.arange(12.0).reshape(12, 1).tolist(), dim=1)),
     r"SplineList\[0\]\.control_points has 12 points, but the knot vectors and degrees give 2 x 3 = 6"),
    ("splinepy string degree", _s(lambda d: d["degrees"].__setitem__(1, "2")), r"SplineList\[0\]\.degrees\[1\] must be an integer, got a string"),
    ("splinepy bool degree", _s(lambda d: d["degrees"].__setitem__(0, True)), r"SplineList\[0\]\.degrees\[0\] must be an integer, got a boolean"),
    ("splinepy string knot", _s(lambda d: d["knot_vectors"][0].__setitem__(0, "0")), r"SplineList\[0\]\.knot_vectors\[0\]\[0\] must be a number, got a string"),
    ("splinepy knots too few", _s(lambda d: d["knot_vectors"].__setitem__(1, [0, 1])),
     r"SplineList\[0\]\.knot_vectors\[1\] has 2 knots, too few for degree 2 \(at least 4\)"),
    ("splinepy knot vector count", _s(lambda d: d["knot_vectors"].pop()), r"SplineList\[0\]\.knot_vectors has 1 entries, but degrees has 2"),
    ("splinepy dim", _s(lambda d: d.update(dim=3)), r"SplineList\[0\]\.dim is 3, but the control points have 2 coordinates"),
    ("splinepy para_dim", _s(lambda d: d.update(para_dim=3)), r"SplineList\[0\]\.para_dim is 3, but degrees has 2 entries"),
    ("splinepy weights count", _s(lambda d: d.update(weights=[[1.0]] * 7)), r"SplineList\[0\]\.weights has 7 entries, but there are 6 control points"),
    ("splinepy weight rows", _s(lambda d: d.update(weights=[[1.0, 1.0]] * 6)), r"SplineList\[0\]\.weights must hold one weight per row, got rows of 2"),
    ("splinepy string weight", _s(lambda d: d["weights"].__setitem__(0, ["1"])), r"SplineList\[0\]\.weights\[0\]\[0\] must be a number, got a string"),
    ("splinepy NURBS without weights", _s(lambda d: d.pop("weights")), r"SplineList\[0\] is missing the field 'weights'"),
    ("splinepy count", _edit(_splinepy_nurbs, lambda d: d.update(NumberOfSplines=3)), r"NumberOfSplines is 3, but SplineList holds 1 spline"),
    ("splinepy empty", _edit(_splinepy_nurbs, lambda d: d.update(SplineList=[])), r"SplineList must hold at least one spline"),
    ("splinepy base64 type", _edit(_splinepy_nurbs, lambda d: d.update(Base64Encoding="no")), r"Base64Encoding must be true or false, got a string"),
    ("splinepy degrees count", _s(lambda d: d.update(degrees=[1, 1, 1, 1])), r"SplineList\[0\]\.degrees must have 1 to 3 entries, got 4"),
    ("splinepy type", _s(lambda d: d.update(SplineType="Bezier")), r"SplineList\[0\]\.SplineType 'Bezier' is not supported \(BSpline or NURBS\)"),
]


@pytest.mark.parametrize("doc, match", [p[1:] for p in PEERS], ids=[p[0].replace(" ", "-") for p in PEERS])
def test_peer_files_are_checked_against_their_data(tmp_path, doc, match):
    path = tmp_path / "peer.json"
    path.write_text(json.dumps(doc))
    reader = io.read_geomdl if "shape" in doc else io.read_splinepy
    for read in (reader, io.read_any):
        with pytest.raises(io.FileFormatError, match=match) as info:
            read(path)
        assert str(info.value).startswith(f"{path}: ")


def test_good_peer_files_still_read(tmp_path):
    path = tmp_path / "g.json"
    path.write_text(json.dumps(_geomdl_surface()))
    (s,) = io.read_any(path)
    assert s.shape == (2, 3) and s.dim == 3
    np.testing.assert_array_equal(s.control_points.reshape(-1, 3), np.arange(18.0).reshape(6, 3))
    path.write_text(json.dumps(_splinepy_nurbs()))
    (t,) = io.read_any(path)
    assert t.shape == (2, 3) and t.dim == 2 and t.rational
    # splinepy runs u fastest
    np.testing.assert_array_equal(t.control_points[1, 0], [2.0, 3.0])


def test_wolfram_text_errors_are_file_format_errors(tmp_path):
    path = tmp_path / "p.wl"
    for text, match in [("{{1, 2}, {3}}", r"not a rectangular"), ("{1, 2}", r"nested list of points of 2 to 4 levels"),
                        ("((9^4095)^4095)^4095", r"p\.wl: the power would be an exact number"), ("{{}}", r"p\.wl: control_points must have"),
                        (b"\xff", r"not UTF-8 text")]:
        path.write_bytes(text if isinstance(text, bytes) else text.encode())
        with pytest.raises(io.FileFormatError, match=match):
            io.read_any(path)


# ----- exports: what the format holds, and what float32 loses ---------------------------


def test_points_of_more_than_three_coordinates_are_refused(tmp_path):
    s = bsolid.BSplineSolid(np.random.default_rng(0).normal(size=(2, 2, 2, 4)))
    for ext in ("vtu", "vtk", "stl", "obj", "ply", "off", "glb"):
        with pytest.raises(ValueError, match=rf"{ext.upper()} holds points of at most 3 coordinates, got 4"):
            io.export_mesh(tmp_path / f"x.{ext}", s)
    assert list(tmp_path.iterdir()) == []


def test_float32_formats_warn_when_triangles_collapse(tmp_path):
    pytest.importorskip("meshio")
    far = shapes.box(size=(1e-3, 1e-3, 1e-3), origin=(1e4, 1e4, 1e4))
    with pytest.warns(io.PrecisionWarning, match=r"STL stores float32 coordinates: (\d+) of (\d+) triangles become degenerate") as rec:
        io.export_mesh(tmp_path / "far.stl", far, plot_points=9)
    n = int(str(rec[0].message).split(": ")[1].split(" of ")[0])
    assert n > 0
    with pytest.warns(io.PrecisionWarning, match=r"GLB stores float32 coordinates"):
        io.export_mesh(tmp_path / "far.glb", far, plot_points=9)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        io.export_mesh(tmp_path / "far.ply", far, plot_points=9)  # float64: nothing lost
        io.export_mesh(tmp_path / "near.stl", shapes.box(), plot_points=9)
    assert issubclass(io.PrecisionWarning, UserWarning)


def test_gltf_export(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    path = tmp_path / "s.gltf"
    io.export_mesh(path, shapes.sphere(), color="red")
    doc = json.loads(path.read_text())
    assert doc["asset"]["version"] == "2.0"
    assert all(b["uri"].startswith("data:") for b in doc["buffers"])  # one self-contained file
    scene = trimesh.load(path)
    mesh = list(scene.geometry.values())[0] if hasattr(scene, "geometry") else scene
    assert len(mesh.faces) == len(shapes.sphere().mesh().boundary(triangles=True))
    assert [p.name for p in tmp_path.iterdir()] == ["s.gltf"]
