"""The ``bsolid`` command, driven as a user would: in a subprocess, and in this
process through ``bsolid.cli.main(argv)`` where a test patches the library."""

import argparse
import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

import bsolid
from bsolid import cli, paper, shapes

BIN = [sys.executable, "-m", "bsolid.cli"]


def run(*args, cwd=None):
    return subprocess.run(BIN + [str(a) for a in args], capture_output=True, text=True, cwd=cwd, timeout=300)


@pytest.fixture(scope="module")
def examples(tmp_path_factory):
    out = tmp_path_factory.mktemp("ex")
    r = run("examples", "--out", out)
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""  # no progress bar in a pipe
    return out


def test_help_everywhere():
    for cmd in ["", "info", "render", "export", "convert", "paper", "examples", "demo"]:
        r = run(*([cmd] if cmd else []), "--help")
        assert r.returncode == 0 and "usage: bsolid" in r.stdout


def test_examples_and_info(examples):
    names = sorted(os.listdir(examples))
    assert "torus.json" in names and "helix.json" in names and len(names) == 10
    r = run("info", examples / "torus.json")
    assert r.returncode == 0
    assert "BSplineSolid(shape=(2, 8, 8)" in r.stdout and "volume 39.4784176044" in r.stdout and "valid:" in r.stdout


def test_render_export_convert(examples, tmp_path):
    r = run("render", examples / "first_example.json", "-o", tmp_path / "f.png", "--lattice", "--view-point", "3,-1.6,0.8",
            "--color", "yellow", "--opacity", "0.2", "--no-boxed", "--size", "400,300")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"
    r = run("export", examples / "torus.json", "-o", tmp_path / "t.vtu", "--plot-points", "3,17,17")
    assert r.returncode == 0, r.stderr
    import meshio

    assert len(meshio.read(tmp_path / "t.vtu").cells_dict["hexahedron"]) == 2 * 16 * 16
    for to in ["geomdl", "splinepy", "bsolid"]:
        out = tmp_path / f"n_{to}.json"
        r = run("convert", examples / "nurbs_example.json", out, "--to", to)
        assert r.returncode == 0, r.stderr
        r = run("convert", out, tmp_path / f"back_{to}.json")
        assert r.returncode == 0, r.stderr
        back = bsolid.load(tmp_path / f"back_{to}.json")
        assert back.control_points.tobytes() == bsolid.load(examples / "nurbs_example.json").control_points.tobytes()
    r = run("convert", examples / "ring_solid.json", tmp_path / "r.wl")
    assert r.returncode == 0 and (tmp_path / "r.wl").read_text().startswith("Graphics3D[GraphicsComplex[")


@pytest.mark.parametrize(
    "args, message",
    [
        (["info", "missing.json"], "bsolid info: missing.json: cannot be read"),
        (["render", "{ex}/torus.json", "-o", "x.gif"], "bsolid render: path must end in .png, .svg, .pdf or .html"),
        (["render", "{ex}/torus.json", "-o", "x.png", "--view-point", "1,2"], "bsolid render: argument --view-point: view_point must be 3 finite numbers, not all zero, got [1.0, 2.0]"),
        (["render", "{ex}/torus.json", "-o", "x.png", "--opacity", "3"], "bsolid render: argument --opacity: must be in [0, 1], got 3"),
        (["render", "{ex}/torus.json"], "bsolid render: the following arguments are required: -o/--output"),
        (["export", "{ex}/torus.json", "-o", "x.dxf"], "bsolid export: path must end in .vtu"),
        (["convert", "{ex}/torus.json", "x.bin"], "bsolid convert: cannot tell the target format"),
        (["convert", "{ex}/torus.json", "x.json", "--to", "geomdl"], "bsolid convert: geomdl has no closed (periodic) splines, and 'torus' is closed: give --clamp"),
        (["info", "{bad}"], "unknown version 9: this bsolid reads version 1"),
    ],
)
def test_errors_exit_2_with_one_line(examples, tmp_path, args, message):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "bsolid", "version": 9, "items": []}))
    args = [a.format(ex=examples, bad=bad) for a in args]
    r = run(*args, cwd=tmp_path)
    assert r.returncode == 2
    assert message in r.stderr
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr


def test_usage_error_exits_2():
    r = run("frobnicate")
    assert r.returncode == 2 and "invalid choice" in r.stderr


def test_paper_progress_stays_quiet_in_a_pipe(tmp_path):
    r = run("paper", "--out", tmp_path / "p", "--format", "pdf")
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""
    assert (tmp_path / "p" / "index.html").exists() and (tmp_path / "p" / "fig9a.pdf").exists()


# ----- issue 10: the CLI as a careless user drives it ---------------------------------


def call(capsys, *args):
    """``bsolid.cli.main`` in this process: (exit code, stdout, stderr)."""
    try:
        rc = cli.main([str(a) for a in args])
    except SystemExit as exc:  # main must return, never exit
        raise AssertionError(f"main raised SystemExit({exc.code!r})") from None
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture
def model(tmp_path):
    """A file of two named splines with metadata, and the path of a one-spline file."""
    path = tmp_path / "model.json"
    bsolid.save(path, [bsolid.io.Entry("torus", shapes.torus(), {"colour": "gold"}), bsolid.io.Entry("ring", paper.ring_solid(), {"n": 3})],
                metadata={"source": "test", "rev": 7})
    return path


def test_version(capsys):
    rc, out, err = call(capsys, "--version")
    assert rc == 0 and out.strip() == f"bsolid {bsolid.__version__}" and err == ""


def test_info_prints_the_names_and_takes_several_files(capsys, model, tmp_path):
    one = tmp_path / "one.json"
    bsolid.save(one, shapes.box(), name="box")
    rc, out, err = call(capsys, "info", model, one)
    assert rc == 0, err
    assert f"{model}:" in out and f"{one}:" in out
    assert "[0] torus: BSplineSolid(" in out and "[1] ring: BSplineSolid(" in out and "[0] box: BSplineSolid(" in out
    assert "colour" in out  # the item's metadata
    # a bad file among good ones: the good ones are listed, one line for the bad one, exit code 2
    rc, out, err = call(capsys, "info", one, tmp_path / "missing.json")
    assert rc == 2 and "[0] box:" in out and err.count("\n") == 1 and "missing.json" in err


def test_export_of_a_model_needs_item(capsys, model, tmp_path):
    out_stl = tmp_path / "x.stl"
    rc, out, err = call(capsys, "export", model, "-o", out_stl)
    assert rc == 2 and not out_stl.exists()
    assert "2 splines" in err and "'torus'" in err and "'ring'" in err and "--item" in err and err.count("\n") == 1
    for item in ("ring", "1"):
        rc, out, err = call(capsys, "export", model, "-o", out_stl, "--item", item, "--plot-points", "3,9,9")
        assert rc == 0, err
        assert out.startswith(f"wrote {out_stl}") and "ring" in out
    rc, out, err = call(capsys, "export", model, "-o", out_stl, "--item", "cube")
    assert rc == 2 and "no item 'cube'" in err and "'torus', 'ring'" in err


def test_export_of_one_spline_names_it(capsys, examples, tmp_path):
    rc, out, err = call(capsys, "export", examples / "torus.json", "-o", tmp_path / "t.obj", "--plot-points", "3,9,9")
    assert rc == 0, err
    assert out.startswith(f"wrote {tmp_path / 't.obj'}") and "torus" in out and "triangles" in out


def test_render_of_a_model_draws_all_and_says_so(capsys, model, tmp_path):
    rc, out, err = call(capsys, "render", model, "-o", tmp_path / "m.png", "--plot-points", "3,9,9", "--size", "64,48")
    assert rc == 0, err
    assert "2 splines" in out and "torus" in out and "ring" in out
    rc, out, err = call(capsys, "render", model, "-o", tmp_path / "r.png", "--item", "ring", "--plot-points", "3,9,9", "--size", "64,48")
    assert rc == 0, err
    assert "ring" in out and "torus" not in out


def test_convert_keeps_names_and_metadata(capsys, model, tmp_path):
    out_json = tmp_path / "copy.json"
    rc, out, err = call(capsys, "convert", model, out_json)
    assert rc == 0, err
    src, dst = bsolid.load_model(model), bsolid.load_model(out_json)
    assert [(e.name, e.metadata) for e in dst] == [("torus", {"colour": "gold"}), ("ring", {"n": 3})]
    assert all(a.spline == b.spline for a, b in zip(src, dst))
    # the file's own metadata: kept once io's load_model hands it over
    assert getattr(dst, "metadata", None) == getattr(src, "metadata", None)


def test_convert_says_what_a_format_cannot_hold(capsys, model, tmp_path):
    rc, out, err = call(capsys, "convert", model, tmp_path / "s.json", "--to", "splinepy", "--clamp")
    assert rc == 0, err
    assert "splinepy" in err and "names" in err and "metadata" in err and err.count("\n") == 1


def test_convert_clamp(capsys, examples, tmp_path):
    rc, out, err = call(capsys, "convert", examples / "torus.json", tmp_path / "g.json", "--to", "geomdl")
    assert rc == 2 and "--clamp" in err and "torus" in err and "s.clamped()" not in err
    rc, out, err = call(capsys, "convert", examples / "torus.json", tmp_path / "g.json", "--to", "geomdl", "--clamp")
    assert rc == 0, err
    (back,) = bsolid.io.read_geomdl(tmp_path / "g.json")
    torus = bsolid.load(examples / "torus.json")
    assert not any(back.closed)
    u = np.linspace(0, 1, 7)
    pts = np.stack(np.meshgrid(u, u, u, indexing="ij"), axis=-1).reshape(-1, 3)
    np.testing.assert_allclose(back.evaluate(pts), torus.evaluate(pts), atol=1e-12)


def test_a_closed_pipe_ends_quietly(examples):
    r, w = os.pipe()
    os.close(r)  # the reader is gone before the first write, as after `| head -1`
    try:
        p = subprocess.run(BIN + ["info", str(examples / "torus.json"), str(examples / "helix.json")], stdout=w, stderr=subprocess.PIPE,
                           text=True, timeout=300)
    finally:
        os.close(w)
    assert p.stderr == "" and p.returncode == 141


def test_ctrl_c_is_one_line_and_exit_130(tmp_path):
    script = (
        "import sys, time\n"
        "import bsolid.cli as cli\n"
        "def slow(args):\n"
        "    print('ready', flush=True)\n"
        "    time.sleep(60)\n"
        "cli._cmd_demo = slow\n"
        "sys.exit(cli.main(['demo']))\n"
    )
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline() == "ready\n"
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=60)
    finally:
        p.kill()
    assert p.returncode == 130 and err == "bsolid: interrupted\n"


def test_ctrl_c_in_process(capsys, monkeypatch, examples):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(bsolid.BSplineSolid, "volume", interrupted)
    rc, out, err = call(capsys, "info", examples / "torus.json")
    assert rc == 130 and err == "bsolid: interrupted\n"


def _actions(parser, where="bsolid"):
    for a in parser._actions:
        yield where, a
        if isinstance(a, argparse._SubParsersAction):
            for choice in a._choices_actions:
                yield where, choice
            for name, sub in a.choices.items():
                yield from _actions(sub, f"{where} {name}")


def test_every_argument_has_a_help_text():
    missing = [f"{where}: {a.dest}" for where, a in _actions(cli._parser()) if not (a.help or "").strip() or a.help == argparse.SUPPRESS]
    assert missing == []


@pytest.mark.parametrize(
    "args, message",
    [
        (["export", "{ex}/torus.json", "-o", "x.stl", "--plot-points", "9223372036854775808"], "--plot-points"),
        (["export", "{ex}/torus.json", "-o", "x.stl", "--plot-points", "-3"], "--plot-points"),
        (["export", "{ex}/torus.json", "-o", "x.stl", "--plot-points", "1000000000"], "--plot-points"),
        (["export", "{ex}/torus.json", "-o", "x.stl", "--plot-points", "2,3"], "--plot-points"),
        (["export", "{ex}/torus.json", "-o", "x.stl", "--plot-points", "1.5"], "--plot-points"),
        (["export", "{ex}/torus.json", "-o", "x.stl", "--plot-points", "5000"], "5000 x 5000 x 5000"),
        (["render", "{ex}/torus.json", "-o", "x.png", "--plot-points", "99999999999999999999999"], "--plot-points"),
        (["render", "{ex}/torus.json", "-o", "x.png", "--size", "9223372036854775808,10"], "--size"),
        (["render", "{ex}/torus.json", "-o", "x.png", "--size", "-5,10"], "--size"),
        (["render", "{ex}/torus.json", "-o", "x.png", "--opacity", "nan"], "--opacity"),
        (["render", "{ex}/torus.json", "-o", "x.png", "--view-point", "1e999,0,0"], "--view-point"),
        (["export", "{ex}/torus.json", "-o", "x.stl", "--item", "9223372036854775808"], "--item"),
        (["export", "{ex}/torus.json", "-o", "x.stl", "--item", "-1"], "--item"),
    ],
)
def test_numbers_out_of_range_are_clean_errors(examples, tmp_path, args, message):
    # in a subprocess: today some of these abort the process or panic
    r = run(*[a.format(ex=examples) for a in args], cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and "Traceback" not in r.stderr and "panicked" not in r.stderr
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("bsolid ")
    assert not (tmp_path / "x.stl").exists() and not (tmp_path / "x.png").exists()


def test_memory_error_is_one_line_and_exit_1(capsys, monkeypatch, examples, tmp_path):
    def no_memory(*args, **kwargs):
        raise MemoryError("cannot allocate 8000000000 bytes for the points")

    monkeypatch.setattr(bsolid.BSplineSolid, "mesh", no_memory)
    rc, out, err = call(capsys, "export", examples / "torus.json", "-o", tmp_path / "t.stl")
    assert rc == 1 and err.count("\n") == 1 and "8000000000 bytes" in err and "memory" in err


def test_value_error_of_the_library_is_one_line_and_exit_2(capsys, monkeypatch, examples, tmp_path):
    def too_big(*args, **kwargs):
        raise ValueError("plot_points asks for 24000000000 bytes, more than the limit of 4294967296\nraise it with ...")

    monkeypatch.setattr(bsolid.BSplineSolid, "mesh", too_big)
    rc, out, err = call(capsys, "export", examples / "torus.json", "-o", tmp_path / "t.stl")
    assert rc == 2 and err == "bsolid export: plot_points asks for 24000000000 bytes, more than the limit of 4294967296\n"


@pytest.mark.parametrize(
    "module, args, extra",
    [
        ("meshio", ["export", "{ex}/torus.json", "-o", "{tmp}/t.stl"], "io"),
        ("meshio", ["export", "{ex}/torus.json", "-o", "{tmp}/t.vtu"], "io"),
        ("trimesh", ["export", "{ex}/torus.json", "-o", "{tmp}/t.glb"], "io"),
        ("pyvista", ["render", "{ex}/torus.json", "-o", "{tmp}/t.png", "--backend", "pyvista"], "vtk"),
    ],
)
def test_a_missing_extra_is_named(capsys, monkeypatch, examples, tmp_path, module, args, extra):
    monkeypatch.setitem(sys.modules, module, None)  # import fails as if it were not installed
    rc, out, err = call(capsys, *[a.format(ex=examples, tmp=tmp_path) for a in args])
    assert rc == 2 and f"pip install bsolid[{extra}]" in err and module in err and err.count("\n") == 1


def test_extras_require(monkeypatch):
    from bsolid import _extras

    assert _extras.require("json", "io") is json
    monkeypatch.setitem(sys.modules, "pyvista", None)
    with pytest.raises(ModuleNotFoundError, match=r"needs pyvista: pip install bsolid\[vtk\]") as info:
        _extras.require("pyvista", "vtk", "to_pyvista()")
    assert info.value.name == "pyvista"


def test_an_empty_export_is_an_error(capsys, tmp_path):
    point = tmp_path / "point.json"
    bsolid.save(point, bsolid.BSplineSolid(np.ones((2, 2, 2, 3))), name="point")  # every sample welds to one point
    rc, out, err = call(capsys, "export", point, "-o", tmp_path / "p.stl")
    assert rc == 1 and "wrote" not in out and not (tmp_path / "p.stl").exists()
    assert "no triangles" in err and "point" in err and err.count("\n") == 1


def test_an_empty_boundary_is_an_error(capsys, monkeypatch, examples, tmp_path):
    # as the paper's first solid, whose fold the meshing welds shut (issue 10)
    monkeypatch.setattr(bsolid.HexMesh, "boundary", lambda self, triangles=False: np.zeros((0, 3 if triangles else 4), dtype=np.int64))
    rc, out, err = call(capsys, "export", examples / "first_example.json", "-o", tmp_path / "fe.stl")
    assert rc == 1 and "wrote" not in out and not (tmp_path / "fe.stl").exists() and "no triangles" in err


def test_a_bare_memory_error_names_the_request(capsys, monkeypatch, examples, tmp_path):
    def no_memory(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(bsolid.BSplineSolid, "mesh", no_memory)
    rc, out, err = call(capsys, "export", examples / "torus.json", "-o", tmp_path / "t.stl", "--plot-points", "3,200,200")
    assert rc == 1 and err == "bsolid export: out of memory: the request is too large for this machine (--plot-points 3,200,200)\n"
