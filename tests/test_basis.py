"""Basis functions: Mathematica's BSplineBasis semantics, closed forms,
scipy as a reference, and the defining properties."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.interpolate import BSpline

import bsolid
from strategies import knot_vectors

U = [0, 0, 0, 1, 2, 3, 3, 3]


def test_papers_fig1_basis_closed_form():
    # N_2 over U = {0,0,0,1,2,3,3,3}: t^2/2, (-2t^2+6t-3)/2, (3-t)^2/2 (uniform quadratic bump)
    t = np.linspace(0, 3, 301)
    want = np.piecewise(t, [t < 1, (t >= 1) & (t < 2), t >= 2],
                        [lambda x: x * x / 2, lambda x: (-2 * x * x + 6 * x - 3) / 2, lambda x: (3 - x) ** 2 / 2])
    np.testing.assert_allclose(bsolid.basis(2, U, 2, t), want, rtol=0, atol=1e-15)
    dwant = np.piecewise(t, [t < 1, (t >= 1) & (t < 2), t >= 2], [lambda x: x, lambda x: 3 - 2 * x, lambda x: x - 3])
    np.testing.assert_allclose(bsolid.basis(2, U, 2, t, deriv=1), dwant, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(bsolid.basis(2, U, 2, t, deriv=3), 0.0)


def test_mathematica_semantics_at_the_ends_and_outside():
    # a clamped basis is 1 at both ends (the last non-empty span applies at the last knot)
    assert bsolid.basis(2, U, 0, 0.0) == 1.0
    assert bsolid.basis(2, U, 4, 3.0) == 1.0
    assert bsolid.basis(2, U, 3, 3.0) == 0.0
    # zero outside [knots[0], knots[-1]], as BSplineBasis
    np.testing.assert_array_equal(bsolid.basis(2, U, 2, [-1.0, 3.5, 100.0]), 0.0)


def test_shape_follows_t():
    t = np.linspace(0, 3, 12).reshape(3, 4)
    assert bsolid.basis(2, U, 1, t).shape == (3, 4)
    assert isinstance(bsolid.basis(2, U, 1, 0.5), float)


def test_piegl_tiller_example_2_3():
    # The NURBS Book, Ex. 2.3/2.4: U = {0,0,0,1,2,3,4,4,5,5,5}, p = 2, u = 5/2
    k = [0, 0, 0, 1, 2, 3, 4, 4, 5, 5, 5]
    vals = [bsolid.basis(2, k, i, 2.5) for i in range(8)]
    assert vals == [0, 0, 0.125, 0.75, 0.125, 0, 0, 0]
    ders = [bsolid.basis(2, k, i, 2.5, deriv=1) for i in (2, 3, 4)]
    assert ders == [-0.5, 0.0, 0.5]


@given(st.integers(0, 5).flatmap(lambda p: st.tuples(st.just(p), st.integers(p + 1, p + 7))).flatmap(
    lambda pn: st.tuples(st.just(pn[0]), st.just(pn[1]), knot_vectors(pn[1], pn[0]))),
    st.integers(0, 2**32 - 1))
def test_against_scipy(case, seed):
    """scipy.interpolate.BSpline with a unit coefficient vector is N_i; compare values and derivatives."""
    p, n, knots = case
    rng = np.random.default_rng(seed)
    lo, hi = knots[p], knots[n]
    t = np.concatenate([[lo, hi], rng.uniform(lo, hi, 50), knots[p:n + 1]])
    for i in range(n):
        c = np.zeros(n)
        c[i] = 1.0
        ref = BSpline(np.array(knots, float), c, p, extrapolate=False)
        for nu in range(min(p, 2) + 1):
            # At the end of the domain of an unclamped vector scipy differentiates
            # from the left (its last base interval); BSplineBasis is defined over
            # the whole knot vector and differentiates from the right there.
            tt = t if nu == 0 or hi == knots[-1] else t[t != hi]
            want = ref(tt, nu=nu)
            got = bsolid.basis(p, knots, i, tt, deriv=nu)
            scale = max(1.0, np.abs(want).max())
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * scale, err_msg=f"i={i} nu={nu}")


@given(st.integers(0, 5).flatmap(lambda p: st.tuples(st.just(p), st.integers(p + 1, p + 7))).flatmap(
    lambda pn: st.tuples(st.just(pn[0]), st.just(pn[1]), knot_vectors(pn[1], pn[0]))),
    st.integers(0, 2**32 - 1))
def test_partition_of_unity_nonnegativity_local_support(case, seed):
    p, n, knots = case
    rng = np.random.default_rng(seed)
    lo, hi = knots[p], knots[n]
    t = np.concatenate([[lo, hi], rng.uniform(lo, hi, 60)])
    vals = np.array([bsolid.basis(p, knots, i, t) for i in range(n)])
    assert (vals >= 0).all()
    np.testing.assert_allclose(vals.sum(axis=0), 1.0, rtol=0, atol=1e-14)
    for i in range(n):
        outside = (t < knots[i]) | (t > knots[i + p + 1])
        assert (vals[i][outside] == 0).all()
    if p >= 1:
        tt = t if hi == knots[-1] else t[t != hi]  # one-sided from the right at an interior knot
        ders = np.array([bsolid.basis(p, knots, i, tt, deriv=1) for i in range(n)])
        np.testing.assert_allclose(ders.sum(axis=0), 0.0, rtol=0, atol=1e-10 * max(1, np.abs(ders).max()))


@given(st.integers(1, 5).flatmap(lambda p: st.tuples(st.just(p), st.integers(p + 1, p + 6))).flatmap(
    lambda pn: st.tuples(st.just(pn[0]), st.just(pn[1]), knot_vectors(pn[1], pn[0]))),
    st.integers(0, 2**32 - 1))
def test_derivative_against_central_differences(case, seed):
    p, n, knots = case
    rng = np.random.default_rng(seed)
    k = np.array(knots)
    lo, hi = k[p], k[n]
    h = 1e-6 * (hi - lo)
    t = rng.uniform(lo, hi, 40)
    # keep away from knots, where a derivative jumps
    t = t[np.min(np.abs(t[:, None] - k[None, :]), axis=1) > 10 * h]
    for i in range(n):
        d = bsolid.basis(p, knots, i, t, deriv=1)
        fd = (bsolid.basis(p, knots, i, t + h) - bsolid.basis(p, knots, i, t - h)) / (2 * h)
        scale = max(1.0, np.abs(d).max())
        np.testing.assert_allclose(d, fd, rtol=0, atol=1e-6 * scale * p / (hi - lo) ** 2 + 1e-7 * scale)


@pytest.mark.parametrize(
    "args, exc, match",
    [
        ((-1, U, 0, 0.5), ValueError, r"degree must be a non-negative integer, got -1"),
        ((2, U, 5, 0.5), ValueError, r"index must be in \[0, 4\], got 5"),
        ((2, U, -1, 0.5), ValueError, r"index must be in \[0, 4\], got -1"),
        ((2, [0, 0, 1, 0.5, 1, 1, 1, 1], 0, 0.5), ValueError, r"knots must be non-decreasing, got knots\[2\] = 1 > knots\[3\] = 0.5"),
        ((2, [0, 0, 0, np.nan, 1, 1, 1], 0, 0.5), ValueError, r"knots must be finite, got NaN at \[3\]"),
        ((2, U, 0, np.nan), ValueError, r"t must be finite, got NaN at \[0\]"),
        ((2, U, 0, np.inf), ValueError, r"t must be finite, got inf"),
        ((2, [0, 1], 0, 0.5), ValueError, r"^knots must have at least degree \+ 2 = 4 values for degree 2, got 2$"),
        ((2.0, U, 0, 0.5), TypeError, r"degree must be an integer, got float 2.0"),
        ((2, U, True, 0.5), TypeError, r"index must be an integer, got bool"),
        ((2, "abc", 0, 0.5), TypeError, r"knots must hold real numbers"),
        ((2, U, 0, "x"), TypeError, r"t must hold real numbers"),
    ],
)
def test_bad_input(args, exc, match):
    with pytest.raises(exc, match=match):
        bsolid.basis(*args)


def test_bad_deriv():
    with pytest.raises(ValueError, match=r"deriv must be a non-negative integer, got -1"):
        bsolid.basis(2, U, 0, 0.5, deriv=-1)
