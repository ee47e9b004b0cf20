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


# ----- limits: linear time, bounded numbers, bounded depth, one error type ------------
#
# Each text below made the old reader hang, recurse until RecursionError, or
# raise OverflowError / TypeError / a bare ValueError.

HOSTILE = [
    ("power-tower", "((9^4095)^4095)^4095", r"exact number of about 12981 bits, more than the limit of 2048 bits .*at position 3$"),
    ("power-of-a-power", "(2^2000)^2000", r"more than the limit of 2048 bits .*at position 8"),
    ("long-product", "*".join(["10^600"] * 8), r"more than the limit of 2048 bits .*at position \d+"),
    ("signs", "-" * 5000 + "1", r"nested more than 64 levels deep at position 64"),
    ("power-chain", "2^" * 3000 + "2", r"nested more than 64 levels deep at position \d+"),
    ("brackets", "Sqrt[" * 200 + "4" + "]" * 200, r"nested more than 64 levels deep at position \d+"),
    ("float-overflow", "{1, 10.^400}", r"overflows float64 at position 7"),
    ("float-power-overflow", "{0.5^-5000.}", r"overflows float64 at position 4"),
    ("complex-power", "{(-8)^(1/3)}", r"not a real number at position 5"),
    ("exact-times-real", "{10^400*1.5}", r"overflows float64 at position 7"),
    ("exponent-digits", "{1*^" + "9" * 5000 + "}", r"exponent .* at position 1"),
    ("long-mantissa", "{" + "1" * 5000 + "}", r"more than 400 digits at position 1"),
    ("integer-out-of-range", "{1, {2, 10^400}}", r"the exact number is outside the range of float64 at position 8"),
    ("broadcast-out-of-range", "{1, {2, 10^300}} * 10^300", r"the element \[1\]\[1\] is an exact number outside the range of float64"),
    ("sqrt-of-huge", "{N[10^400]}", r"the argument of N overflows float64 at position 1"),
    ("unclosed-comment", "{1, (* 2}", r"unclosed comment at position 4"),
    ("many-open-comments", "(*" * 20000, r"unclosed comment at position 0"),
]


@pytest.mark.parametrize("text, match", [h[1:] for h in HOSTILE], ids=[h[0] for h in HOSTILE])
def test_hostile_text_is_refused_quickly(text, match):
    with pytest.raises(wl.WLSyntaxError, match=match):
        wl.loads(text)


def test_syntax_error_is_a_value_error():
    assert issubclass(wl.WLSyntaxError, ValueError)


def test_limits_are_module_constants_and_can_be_raised(monkeypatch):
    text = "{" * 70 + "1" + "}" * 70
    with pytest.raises(wl.WLSyntaxError, match="nested more than 64 levels"):
        wl.loads(text)
    monkeypatch.setattr(wl, "MAX_DEPTH", 80)
    v = wl.loads(text)
    for _ in range(70):
        (v,) = v
    assert v == 1
    with pytest.raises(wl.WLSyntaxError, match="2048 bits"):
        wl.loads("{2^3000/2^2999}")
    monkeypatch.setattr(wl, "MAX_INT_BITS", 4096)
    assert wl.loads("{2^3000/2^2999}") == [2]


def test_even_a_huge_depth_limit_never_gives_recursion_error(monkeypatch):
    monkeypatch.setattr(wl, "MAX_DEPTH", 10**9)
    with pytest.raises(wl.WLSyntaxError, match=r"nested too deeply for Python at position \d+"):
        wl.loads("{" * 100_000 + "}" * 100_000)


def test_comments_nest_and_positions_count_them():
    assert wl.loads("(* a (* b *) c *) {1, (* x *) 2}") == [1, 2]
    with pytest.raises(wl.WLSyntaxError, match=r"unexpected character '#' at position 14"):
        wl.loads("(* comment *) #")


def _operations(monkeypatch, text):
    """How many scalar operations loads does on ``text``."""
    calls = []
    real = wl._scalar
    monkeypatch.setattr(wl, "_scalar", lambda *a: calls.append(1) or real(*a))
    wl.loads(text)
    return len(calls)


def test_work_is_linear_in_the_text(monkeypatch):
    # the old tokenizer re-stripped the rest of the text at every token (200k
    # numbers: 27 s); count the characters the tokenizer looks at instead of timing
    seen = []
    real = wl._TOKEN.match
    n = 4000
    text = "{" + ",".join(["-1.5*^-3"] * n) + "}"

    class Spy:
        def match(self, s, pos=0):
            seen.append(pos)
            return real(s, pos)

    monkeypatch.setattr(wl, "_TOKEN", Spy())
    wl.loads(text)
    assert len(seen) <= 3 * n + 2
    monkeypatch.undo()
    # broadcasting a scalar over a list costs one operation per element, so a
    # chain of them is bounded by the text's length
    big = "{" + ",".join(["1"] * 1000) + "}" + "*2" * 5000
    with pytest.raises(wl.WLSyntaxError, match=r"more than \d+ arithmetic operations .* at position \d+"):
        wl.loads(big)
    assert _operations(monkeypatch, "{1, 2, 3} * 2 + {1, 1, 1}") == 6


def test_large_list_reads():
    n = 200_000
    got = wl.loads("{" + ",".join(["0.125"] * n) + "}")
    assert len(got) == n and got[-1] == 0.125
