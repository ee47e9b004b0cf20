"""Wolfram Language text: the paper's own input pastes straight in; meshes
come out as Graphics3D expressions."""

import numpy as np
import pytest

import bsolid
from bsolid import paper, wl

# In[13] of the paper, as printed
IN13 = """points=
         {{{-2,0},{-3/2,0},{-1,0}},{{-2,-2},{-3/2,-3/2},{-1,-1}},
         {{0,-2},{0,-3/2},{0,-1}},{{2,-2},{3/2,-3/2},{1,-1}},
         {{2,0},{3/2,0},{1,0}},{{2,2},{3/2,3/2},{1,1}},
         {{0,2},{0,3/2},{0,1}},{{-2,2},{-3/2,3/2},{-1,1}},
         {{-2,0},{-3/2,0},{-1,0}}};"""


def test_the_papers_points_paste_in():
    pts = np.array(wl.loads(IN13), dtype=float)
    np.testing.assert_array_equal(pts, np.array(paper.RING_POINTS_2D, dtype=float))
    s = bsolid.BSplineSurface(pts, degree=2, knots=paper.RING_SURFACE_KNOTS)
    assert s == paper.ring_surface()


@pytest.mark.parametrize(
    "text, value",
    [
        ("{1, -2, 3/4, -3/2}", [1, -2, 0.75, -1.5]),
        ("{0.25`, 0.25`20., 1.5`30}", [0.25, 0.25, 1.5]),
        ("{1.*^3, 2.5*^-3, 7*^2}", [1000.0, 0.0025, 700]),
        ("{Sqrt[2]/2, -Sqrt[3], Sqrt[4]}", [2**0.5 / 2, -(3**0.5), 2]),
        ("{2^3, (1 + 2)/4, 2 Pi}".replace(" Pi", "*Pi"), [8, 0.75, 2 * np.pi]),
        ("(* a comment *) {1, 2}", [1, 2]),
        ("{{}}", [[]]),
    ],
)
def test_number_syntax(text, value):
    got = wl.loads(text)
    np.testing.assert_allclose(np.array(got, dtype=float), np.array(value, dtype=float), rtol=0, atol=0)


def test_precision_of_reals_is_one_rounding():
    assert wl.loads("{3.0*^-5}") == [3e-5]
    assert wl.loads("{0.1}") == [0.1]


@pytest.mark.parametrize(
    "text, match",
    [
        ("{1, 2", r"expected '}' at position 5"),
        ("{1,, 2}", r"unexpected ',' at position 3"),
        ("{Foo[1]}", r"unknown symbol 'Foo'"),
        ("{1/0}", r"division by zero"),
        ("{1} {2}", r"unexpected '\{'"),
        ("{#}", r"unexpected character '#'"),
        ("{" * 100 + "}" * 100, r"nested more than 64 levels"),
        ("{Sqrt[-1]}", r"Sqrt of a negative number"),
        ("{1*^999999999}", r"outside the range of float64"),
        ("{1.5*^400}", r"not finite|outside the range"),
    ],
)
def test_bad_text(text, match):
    with pytest.raises(wl.WLSyntaxError, match=match):
        wl.loads(text)


def test_dumps_graphics_complex():
    m = paper.ring_solid().mesh(plot_points=(2, 9, 2))
    text = wl.dumps(m)
    assert text.startswith("Graphics3D[GraphicsComplex[{{") and text.endswith("}]]]")
    pts_txt, faces_txt = text[len("Graphics3D[GraphicsComplex["):-3].split(", Polygon[")
    pts = np.array(wl.loads(pts_txt.replace(".,", ".0,").replace(".}", ".0}")), dtype=float)
    np.testing.assert_array_equal(pts, m.points)  # read back bit for bit
    faces = wl.loads(faces_txt)
    quads, tris = m.boundary_faces()
    assert len(faces) == len(quads) + len(tris)
    assert min(min(f) for f in faces) == 1 and max(max(f) for f in faces) == len(m.points)  # 1-based


from hypothesis import given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@given(st.text(alphabet="{}[](),+-*/^`.0123456789 SqrtPi=;aE", max_size=60))
def test_loads_raises_only_syntax_errors(text):
    try:
        wl.loads(text)
    except wl.WLSyntaxError:
        pass


@given(st.recursive(st.floats(allow_nan=False, allow_infinity=False) | st.integers(-10**6, 10**6), lambda c: st.lists(c, min_size=1, max_size=4), max_leaves=20))
def test_numbers_written_as_wl_read_back(value):
    def fmt(v):
        if isinstance(v, list):
            return "{" + ",".join(fmt(x) for x in v) + "}"
        return wl._fmt(v) if isinstance(v, float) else str(v)

    def norm(v):
        return [norm(x) for x in v] if isinstance(v, list) else float(v)

    assert norm(wl.loads(fmt(value))) == norm(value)
