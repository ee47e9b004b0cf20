"""Accuracy against an exact reference (docs/accuracy.md).

The reference is Cox-de Boor in exact rational arithmetic (``fractions``) on
the very floats bsolid was given or produced: it measures the error of an
operation's result, not of its evaluation.
"""

from __future__ import annotations

import os
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import bsolid

EPS = np.finfo(float).eps


# ----- the exact reference ---------------------------------------------------


def exact_curve(knots, p, cp, x):
    """r(x) of a polynomial curve, exactly: the de Boor triangle in Fractions."""
    t = [Fraction(k) for k in knots]
    n = len(knots) - p - 1
    x = Fraction(x)
    # last span s in [p, n-1] with t[s] <= x (the right end in the last span)
    s = p
    for i in range(p, n):
        if t[i] <= x:
            s = i
    d = [[Fraction(c) for c in cp[j]] for j in range(s - p, s + 1)]
    for r in range(1, p + 1):
        for j in range(p, r - 1, -1):
            i = j + s - p
            den = t[i + p + 1 - r] - t[i]
            a = (x - t[i]) / den
            d[j] = [(1 - a) * u + a * v for u, v in zip(d[j - 1], d[j])]
    return d[p]


def sample_params(knots, p, n):
    """Every distinct knot in the domain, each span's midpoint and quarter points."""
    lo, hi = knots[p], knots[n]
    ks = sorted({k for k in knots if lo <= k <= hi})
    xs = list(ks)
    for a, b in zip(ks, ks[1:]):
        xs += [a + (b - a) / 4, a + (b - a) / 2, a + 3 * (b - a) / 4]
    return xs


@st.composite
def clustered_curves(draw, max_degree=12):
    """A clamped polynomial curve of degree 0..max_degree whose interior knots
    come in clusters 1e-3 to 1e-12 apart, with multiplicities up to the degree
    (degree 0: one piece, the only kind that can be elevated)."""
    p = draw(st.integers(0, max_degree))
    lo = draw(st.sampled_from([0.0, -1.0, 3.0, 1e6, -2e-6]))
    length = draw(st.sampled_from([1.0, 7.0, 1e-6, 1e6]))
    interior = []
    for _ in range(draw(st.integers(0, 4)) if p > 0 else 0):
        centre = lo + length * draw(st.floats(0.05, 0.95))
        gap = length * 10.0 ** -draw(st.integers(3, 12))
        for k in range(draw(st.integers(1, 3))):
            v = centre + k * gap
            m = draw(st.integers(1, p))
            interior += [v] * m
    interior.sort()
    # keep every multiplicity within the degree after sorting
    kept = []
    for v in interior:
        if kept.count(v) < p and lo < v < lo + length:
            kept.append(v)
    knots = [lo] * (p + 1) + kept + [lo + length] * (p + 1)
    n = len(knots) - p - 1
    seed = draw(st.integers(0, 2**32 - 1))
    cp = np.random.default_rng(seed).uniform(-1, 1, size=(n, 2))
    return p, knots, cp


def net_error(p, knots, cp, q, knots2, cp2):
    """max |r2(x) - r(x)| / max |P| over the sample parameters, both exact."""
    n, n2 = len(knots) - p - 1, len(knots2) - q - 1
    size = float(np.abs(cp).max())
    worst = 0.0
    for x in sample_params(knots, p, n):
        a = exact_curve(knots, p, cp, x)
        b = exact_curve(knots2, q, cp2, x)
        worst = max(worst, max(float(abs(u - v)) for u, v in zip(a, b)) / size)
    return worst


# ----- degree elevation --------------------------------------------------------

ELEVATION_TOL = 64 * EPS  # measured worst case: docs/accuracy.md
EXAMPLES = int(os.environ.get("BSOLID_ACCURACY_EXAMPLES", "80"))


@settings(max_examples=EXAMPLES)
@given(clustered_curves(), st.integers(1, 2))
def test_elevation_keeps_the_geometry_exactly(curve, times):
    """The elevated net, evaluated exactly, is the original curve to rounding,
    for degrees 0 to 12 and knots clustered down to 1e-12 of the domain."""
    p, knots, cp = curve
    c = bsolid.BSplineCurve(cp, degree=p, knots=knots)
    e = c.elevate_degree(times)
    assert e.degree == p + times
    err = net_error(p, knots, cp, e.degree, np.asarray(e.knots).tolist(), np.asarray(e.control_points))
    assert err <= ELEVATION_TOL, err


@pytest.mark.parametrize(
    "p, gap",
    [(6, 1e-6), (8, 1e-8), (12, None), (3, 1e-15)],
    ids=["deg6-gap1e-6", "deg8-gap1e-8", "deg12-uniform", "deg3-gap1e-15"],
)
def test_elevation_cases_of_the_audit(p, gap):
    """The audit's cases (issue 17): two interior knots `gap` apart (or uniform
    knots) moved the elevated curve by up to 6e6 relative."""
    if gap is None:
        interior = [i / 10 for i in range(1, 10)]
    else:
        interior = [0.4, 0.4 + gap]
    knots = [0.0] * (p + 1) + interior + [1.0] * (p + 1)
    n = len(knots) - p - 1
    cp = np.random.default_rng(17).uniform(-1, 1, size=(n, 2))
    e = bsolid.BSplineCurve(cp, degree=p, knots=knots).elevate_degree(1)
    err = net_error(p, knots, cp, p + 1, np.asarray(e.knots).tolist(), np.asarray(e.control_points))
    assert err <= ELEVATION_TOL, err


def test_elevation_of_a_solid_keeps_the_geometry():
    """A NURBS solid of degree (2, 1, 3) with clustered knots, elevated in each
    direction: the same solid to rounding at random points."""
    rng = np.random.default_rng(5)
    ku = [0, 0, 0, 0.3, 0.3 + 1e-9, 1, 1, 1]
    kv = [0, 0, 0.5, 0.5 + 1e-7, 1, 1]
    kw = [0, 0, 0, 0, 0.2, 0.2000001, 0.7, 1, 1, 1, 1]
    shape = (len(ku) - 3, len(kv) - 2, len(kw) - 4)
    s = bsolid.BSplineSolid(
        rng.uniform(-1, 1, size=(*shape, 3)), degree=(2, 1, 3), knots=[ku, kv, kw],
        weights=rng.uniform(0.5, 2, size=shape),
    )
    x = rng.uniform(0, 1, size=(400, 3))
    ref = s.evaluate(x)
    for d in range(3):
        e = s.elevate_degree(**{"uvw"[d]: 1})
        err = np.abs(e.evaluate(x) - ref).max()
        assert err <= 1e-14, (d, err)


def test_elevation_matrix_is_convex():
    """Every elevated control point is a convex combination of the old ones:
    elevating the identity (one coordinate per point) gives non-negative rows
    summing to 1, so the elevated net can never leave the old one's hull."""
    p = 5
    knots = [0.0] * 6 + [0.3, 0.3 + 1e-10, 0.3 + 2e-10, 0.8] + [1.0] * 6
    n = len(knots) - p - 1
    e = bsolid.BSplineCurve(np.eye(n), degree=p, knots=knots).elevate_degree(1)
    m = np.asarray(e.control_points)
    assert (m >= 0).all()
    np.testing.assert_allclose(m.sum(axis=1), 1.0, rtol=0, atol=8 * EPS)


# ----- the fast degree-2/3 kernels at every span length -----------------------


def exact_curve_derivative(knots, p, cp, x):
    """r'(x) exactly: the hodograph's control points, then de Boor."""
    t = [Fraction(k) for k in knots]
    n = len(knots) - p - 1
    q = []
    for i in range(n - 1):
        den = t[i + p + 1] - t[i + 1]
        q.append([p * (Fraction(b) - Fraction(a)) / den if den else Fraction(0) for a, b in zip(cp[i], cp[i + 1])])
    return exact_curve(knots[1:-1], p - 1, q, x)


SPANS = [5e-324, 1e-310, 2.3e-308, 1e-300, 1e-200, 1e-155, 1e-103, 1e-20, 1.0, 1e20, 1e110, 1e200, 1e300, 1.7e308]


@pytest.mark.parametrize("p", [1, 2, 3])
@pytest.mark.parametrize("h", SPANS)
@pytest.mark.parametrize("where", ["alone", "among"])
def test_fast_kernels_at_every_span_length(p, h, where):
    """Values and derivatives of degree 1-3 curves whose span (alone, or one
    span among unit spans) has length h, from the smallest positive float to
    the largest finite domain: within a few eps of the exact reference (the
    power form is scaled to its span, or the kernel falls back)."""
    if where == "alone":
        knots = [0.0] * (p + 1) + [h] * (p + 1)
    else:
        if h > 1e300:
            pytest.skip("spans beside it would overflow the domain")
        # unit spans, then [0, h], then spans of length h and max(h, 1)
        knots = [-2.0] * (p + 1) + [-1.0, 0.0, h, 2 * h] + [2 * h + max(h, 1.0)] * (p + 1)
    n = len(knots) - p - 1
    cp = np.random.default_rng(3).uniform(-1, 1, size=(n, 2))
    c = bsolid.BSplineCurve(cp, degree=p, knots=knots)
    lo, hi = knots[p], knots[n]
    span_lo, span_hi = 0.0, h
    xs = sorted({lo, hi, span_lo, span_hi, span_lo + (span_hi - span_lo) * 0.3,
                 span_lo + (span_hi - span_lo) * 0.5, span_lo + (span_hi - span_lo) * 0.8,
                 lo + (hi - lo) * 0.9})
    got = c.evaluate(np.array(xs))
    for x, g in zip(xs, got):
        want = [float(v) for v in exact_curve(knots, p, cp, x)]
        assert np.abs(g - want).max() <= 8 * EPS, (x, g, want)
    # derivatives: relative to their own size; an exact derivative beyond
    # float64 must be an error, not an inf
    exact = [exact_curve_derivative(knots, p, cp, x) for x in xs]
    size = max(1, max(abs(v) for row in exact for v in row))
    if size > Fraction(np.finfo(float).max):
        with pytest.raises(ValueError, match="finite|overflow"):
            c.jacobian(np.array(xs))
        return
    jac = c.jacobian(np.array(xs))[:, :, 0]
    err = max(abs(Fraction(g) - v) for grow, row in zip(jac, exact) for g, v in zip(grow, row))
    assert err <= 64 * EPS * size, (float(err / size), xs)


@pytest.mark.parametrize("h", [1e-300, 1e-120, 1e110, 1e250])
def test_fast_kernels_agree_with_the_grid_on_solids(h):
    """A cubic solid with one extreme span per direction: scattered values
    and Jacobians equal the grid's values and the general derivative path."""
    k = [0.0] * 4 + [h] + [2 * h] * 4
    s = bsolid.BSplineSolid(np.random.default_rng(1).uniform(-1, 1, (5, 5, 5, 3)), degree=3,
                            knots=[k, k, k], weights=np.random.default_rng(2).uniform(0.5, 2, (5, 5, 5)))
    g = np.array([0.0, 0.3 * h, h, 1.7 * h, 2 * h])
    grid = s.evaluate_grid(g, g, g)
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    np.testing.assert_allclose(s.evaluate(x), grid.reshape(-1, 3), rtol=0, atol=8 * EPS * 3)
    if 1 / h < 1e300:
        jac = s.jacobian(x)
        for j, e in enumerate([(1, 0, 0), (0, 1, 0), (0, 0, 1)]):
            d = s.derivative(x, deriv=e)
            np.testing.assert_allclose(jac[:, :, j], d, rtol=0, atol=1e-13 * np.abs(d).max())
