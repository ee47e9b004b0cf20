"""The ``bsolid`` command, driven as a user would, in a subprocess."""

import json
import os
import subprocess
import sys

import pytest

import bsolid
from bsolid import shapes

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
        (["render", "{ex}/torus.json", "-o", "x.gif"], "bsolid render: path must end in .png, .svg or .pdf"),
        (["render", "{ex}/torus.json", "-o", "x.png", "--view-point", "1,2"], "bsolid render: --view-point needs 3 numbers, got 2"),
        (["render", "{ex}/torus.json", "-o", "x.png", "--opacity", "3"], "bsolid render: --opacity must be in [0, 1], got 3.0"),
        (["export", "{ex}/torus.json", "-o", "x.dxf"], "bsolid export: path must end in .vtu"),
        (["convert", "{ex}/torus.json", "x.bin"], "bsolid convert: cannot tell the target format"),
        (["convert", "{ex}/torus.json", "x.json", "--to", "geomdl"], "bsolid convert: geomdl has no closed (periodic) splines"),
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
