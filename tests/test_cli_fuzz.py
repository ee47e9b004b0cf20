"""Arbitrary command lines through ``bsolid.cli.main(argv)`` in this process:
the real commands and options with random values, and random tokens. Each
run returns an exit code of 0, 1, 2 or 130 (or argparse's SystemExit with one
of them) and never raises anything else: no traceback, no panic.

Files live in a temporary folder, which is also the working directory, so
that every path a run reads or writes is relative and lands there. Random text has no '/'
and no '.', so it cannot name a path outside it. Two things are shrunk for a
short time budget and nothing else: the command line's sample limit (the logic
is the same, the meshes are small) and ``paper`` (9 figures, 7 s), which the
test replaces by a stub after its arguments are parsed. pyvista counts as not
installed, so that ``--backend pyvista`` never opens a VTK window.
"""

import contextlib
import io
import os
import sys

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import bsolid
from bsolid import cli, paper, shapes

ALLOWED = {0, 1, 2, 130}
COMMANDS = ["info", "render", "export", "convert", "paper", "examples", "demo", "--version", "--help", "-h", "frobnicate"]
OPTIONS = ["-o", "--output", "--item", "--plot-points", "--view-point", "--lattice", "--cells", "--color", "--opacity", "--boxed",
           "--no-boxed", "--axes", "--size", "--backend", "--to", "--clamp", "--out", "--format", "--help", "--version", "-x", "--"]
OUTPUTS = ["o.stl", "o.vtu", "o.vtk", "o.obj", "o.ply", "o.off", "o.glb", "o.gltf", "o.png", "o.svg", "o.pdf", "o.json", "o.wl", "o.m",
           "o.gif", "o", "sub/o.stl", "o.STL"]

text = st.text(st.characters(blacklist_characters="/.", blacklist_categories=("Cs",)), max_size=12)
numbers = (
    st.integers().map(str)
    | st.floats().map(repr)
    | st.lists(st.integers(-10, 2000), min_size=1, max_size=4).map(lambda v: ",".join(map(str, v)))
    | st.sampled_from(["2", "3", "3,5,5", "0", "-1", "-3", "9223372036854775808", "18446744073709551616", "1000000000", "1e309",
                       "nan", "inf", "-inf", "1.5", "0.5", "1,2", "1,2,3,4", "", " ", ",", "0,0,0", "1e999,0,0", "64,48", "16,16"])
)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("fuzz")
    bsolid.save(d / "box.json", shapes.box(), name="box")
    bsolid.save(d / "model.json", [bsolid.io.Entry("box", shapes.box()), bsolid.io.Entry("flat", shapes.box().boundary()[4], {"k": 1}),
                                   bsolid.io.Entry(None, bsolid.BSplineCurve([[0, 0, 0], [1, 0, 0], [1, 1, 0]]))], metadata={"m": 1})
    bsolid.save(d / "closed.json", shapes.torus(), name="torus")
    bsolid.save(d / "point.json", bsolid.BSplineSolid(np.ones((2, 2, 2, 3))), name="point")
    bsolid.io.write_geomdl(d / "geomdl.json", [shapes.box()])
    (d / "net.wl").write_text("{{{0,0},{1,0}},{{0,1},{1,1}}}")
    (d / "bad.json").write_text('{"format": "bsolid", "version": 1, "items": [')
    (d / "empty.json").write_bytes(b"")
    (d / "sub").mkdir()
    return d


#: The files of ``folder``, by their names: the tests run in it.
INPUTS = ["box.json", "model.json", "closed.json", "point.json", "geomdl.json", "net.wl", "bad.json", "empty.json", "missing.json", "sub"]


FLAGS = ["--lattice", "--cells", "--boxed", "--no-boxed", "--axes", "--clamp"]
#: Each command's required options and its other options.
SPEC = {
    "info": ([], []),
    "render": (["-o"], ["--item", "--plot-points", "--view-point", "--lattice", "--cells", "--color", "--opacity", "--boxed", "--no-boxed",
                        "--axes", "--size", "--backend"]),
    "export": (["-o"], ["--item", "--plot-points"]),
    "convert": ([], ["--to", "--clamp", "--item"]),
    "paper": (["--out"], ["--format"]),
    "examples": (["--out"], []),
    "demo": ([], []),
}
counts = st.lists(st.integers(-3, 40), min_size=1, max_size=4).map(lambda v: ",".join(map(str, v)))


def mostly(good, bad):
    """``good`` three times in four."""
    good = st.sampled_from(good) if isinstance(good, list) else good
    return st.integers(0, 3).flatmap(lambda k: good if k else bad)  # (one_of would flatten and weigh every branch of bad as one)


VALUES = {
    "--item": mostly(["box", "flat", "torus", "point", "nope", "0", "1", "2", "3", "-1"], numbers | text),
    "--plot-points": mostly(counts, numbers),
    "--view-point": mostly(["3,-1.6,0.8", "0,0,1", "0,0,0"], numbers),
    "--opacity": mostly(["0", "0.3", "1"], numbers),
    "--size": mostly(["64,48", "16,16", "15,16"], numbers),
    "--color": mostly(["red", "#ff0000", "nocolour", ""], text),
    "--backend": mostly(["matplotlib", "pyvista"], text),
    "--to": mostly(["bsolid", "geomdl", "splinepy", "wl"], text),
    "--out": mostly(["out", "sub"], text),
    "--format": mostly(["png", "svg", "pdf", "gif"], text),
}
PICTURES = ["o.png", "o.svg", "o.pdf"]
MESHES = ["o.stl", "o.vtu", "o.vtk", "o.obj", "o.ply", "o.off", "o.glb", "o.gltf"]


@st.composite
def command_lines(draw):
    inputs = INPUTS
    token = st.sampled_from(COMMANDS + OPTIONS) | st.sampled_from(inputs) | st.sampled_from(OUTPUTS) | numbers | text
    if draw(st.integers(0, 2)) == 0:
        return draw(st.lists(token, max_size=8))  # anything at all
    cmd = draw(st.sampled_from(list(SPEC)))
    required, optional = SPEC[cmd]
    argv = [cmd]
    if cmd in ("info", "render", "export", "convert") and draw(st.integers(0, 9)):
        argv += draw(st.lists(st.sampled_from(inputs), min_size=1, max_size=2 if cmd == "info" else 1))
    if cmd == "convert" and draw(st.integers(0, 9)):
        argv.append(draw(mostly(["o.json", "o.wl", "o.m"], st.sampled_from(OUTPUTS) | text)))
    values = dict(VALUES, **{"-o": mostly(PICTURES if cmd == "render" else MESHES, st.sampled_from(OUTPUTS) | text)})
    opts = [o for o in required if draw(st.integers(0, 9))]
    opts += draw(st.lists(st.sampled_from(optional), max_size=4)) if optional else []
    if draw(st.integers(0, 4)) == 0:
        opts.append(draw(st.sampled_from(OPTIONS)))
    for opt in opts:
        argv.append(opt)
        if opt in values and draw(st.integers(0, 19)):
            argv.append(draw(values[opt]))
    if draw(st.integers(0, 9)) == 0:
        argv.insert(draw(st.integers(0, len(argv))), draw(token))
    return argv


def _paper_stub(out, fmt="png", progress=None):
    os.makedirs(out, exist_ok=True)
    return [os.path.join(out, f"fig1.{fmt}"), os.path.join(out, "index.html")]


@settings(max_examples=int(os.environ.get("BSOLID_HYPOTHESIS_EXAMPLES", "60")) * 2)
@given(argv=command_lines())
@example(argv=["render", "model.json", "-o", "o.png", "--size", "64,48", "--plot-points", "3", "--lattice", "--item", "box", "--item", "2"])
@example(argv=["render", "net.wl", "-o", "o.svg", "--size", "16,16", "--cells", "--opacity", "0.5", "--color", "red", "--axes", "--no-boxed"])
@example(argv=["export", "model.json", "-o", "o.vtu", "--item", "flat", "--plot-points", "4,5"])
@example(argv=["export", "point.json", "-o", "o.stl"])
@example(argv=["export", "box.json", "-o", "o.glb", "--plot-points", "200"])
@example(argv=["convert", "closed.json", "o.json", "--to", "splinepy", "--clamp"])
@example(argv=["convert", "model.json", "o.wl", "--item", "1"])
@example(argv=["info", "model.json", "geomdl.json", "net.wl", "bad.json"])
def test_any_command_line_gives_an_exit_code(folder, argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.chdir(folder), pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        mp.setattr(cli, "MAX_SAMPLES", 20_000)
        mp.setattr(paper, "figures", _paper_stub)
        mp.setitem(sys.modules, "pyvista", None)  # --backend pyvista: the missing-extra path everywhere (no VTK window headless)
        try:
            rc = cli.main(argv)
        except SystemExit as exc:
            rc = exc.code
        except BaseException as exc:  # noqa: BLE001 - a panic is a BaseException, and any of them fails the test
            raise AssertionError(f"bsolid {' '.join(argv)!r} raised {type(exc).__name__}: {exc}") from exc
    assert isinstance(rc, int) and rc in ALLOWED, (argv, rc, err.getvalue())
    if rc != 0:
        msg = err.getvalue()
        assert msg.strip() and "Traceback" not in msg, (argv, msg)
        assert msg.startswith("bsolid"), (argv, msg)
