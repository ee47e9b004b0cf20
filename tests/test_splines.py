"""Curves, surfaces and solids: references (scipy's NdBSpline, closed forms)
and properties (hypothesis over random valid splines)."""

import pickle

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.interpolate import NdBSpline

import bsolid
from strategies import CLASSES, random_params, scale, splines


def scipy_reference(s):
    """scipy's NdBSpline for the numerator (w P) and the denominator (w) of ``s``."""
    nd = s._NDIR
    knots = [s.knots] if nd == 1 else list(s.knots)
    degs = [s.degree] if nd == 1 else list(s.degree)
    cp = np.asarray(s.control_points)
    w = np.ones(cp.shape[:-1]) if s.weights is None else np.asarray(s.weights)
    num = NdBSpline(tuple(knots), w[..., None] * cp, tuple(degs))
    den = NdBSpline(tuple(knots), w, tuple(degs))
    return num, den


# ----- references -------------------------------------------------------


@given(splines(closed=False), st.integers(0, 2**32 - 1))
def test_evaluate_against_scipy_ndbspline(s, seed):
    """Polynomial and rational splines agree with scipy.interpolate.NdBSpline to 1e-12."""
    num, den = scipy_reference(s)
    x = random_params(s, 64, seed)
    want = num(x) / den(x)[:, None]
    got = s.evaluate(x if s._NDIR > 1 else x[:, 0])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * scale(s))


@given(splines(closed=False), st.integers(0, 2**32 - 1))
def test_first_derivatives_against_scipy_quotient_rule(s, seed):
    """d r / du_d = (A_d w - A w_d) / w^2 with A, w and their derivatives from scipy."""
    num, den = scipy_reference(s)
    x = random_params(s, 32, seed)[2:]  # interior points: at the domain end scipy and bsolid agree too, but keep it simple
    nd = s._NDIR
    a, w = num(x), den(x)[:, None]
    for d in range(nd):
        nu = [0] * nd
        nu[d] = 1
        a_d, w_d = num(x, nu=nu), den(x, nu=nu)[:, None]
        want = (a_d * w - a * w_d) / (w * w)
        got = s.derivative(x if nd > 1 else x[:, 0], nu if nd > 1 else 1)
        tol = 1e-11 * max(1.0, np.abs(want).max())
        np.testing.assert_allclose(got, want, rtol=0, atol=tol)


@given(splines(closed=False, rational=False), st.integers(0, 2**32 - 1))
def test_mixed_derivatives_of_polynomial_against_scipy(s, seed):
    num, _ = scipy_reference(s)
    x = random_params(s, 16, seed)[2:]
    nd = s._NDIR
    rng = np.random.default_rng(seed)
    nu = [int(k) for k in rng.integers(0, 3, nd)]
    want = num(x, nu=nu)
    got = s.derivative(x if nd > 1 else x[:, 0], nu if nd > 1 else nu[0])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-10 * max(1.0, np.abs(want).max()))


@pytest.mark.parametrize("dim", [4, 5, 7])
def test_high_physical_dimension_against_scipy(dim):
    """Strides above 4 take the generic kernels; compare values, derivatives and grids."""
    rng = np.random.default_rng(dim)
    s = bsolid.BSplineSurface(rng.normal(size=(5, 4, dim)), degree=(2, 3), weights=rng.uniform(0.5, 2, (5, 4)))
    num, den = scipy_reference(s)
    x = rng.uniform(0, 1, (50, 2))
    np.testing.assert_allclose(s.evaluate(x), num(x) / den(x)[:, None], rtol=0, atol=1e-13)
    a, w = num(x), den(x)[:, None]
    a_u, w_u = num(x, nu=(1, 0)), den(x, nu=(1, 0))[:, None]
    np.testing.assert_allclose(s.derivative(x, (1, 0)), (a_u * w - a * w_u) / w**2, rtol=0, atol=1e-11)
    g = np.linspace(0, 1, 7)
    mesh = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    np.testing.assert_allclose(s.evaluate_grid(g, g).reshape(-1, dim), s.evaluate(mesh), rtol=0, atol=1e-13)


def test_exact_circle_from_quadratic_rational_arcs():
    """A full circle of four 90-degree rational quadratic arcs (weights 1, sqrt(2)/2)
    sits at radius 1 to a few ulps (closed form)."""
    r2 = np.sqrt(0.5)
    pts = [[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]]
    w = [1, r2, 1, r2, 1, r2, 1, r2, 1]
    c = bsolid.BSplineCurve(pts, degree=2, knots=[0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4], weights=w)
    t = np.linspace(0, 4, 4001)
    p = c.evaluate(t)
    np.testing.assert_allclose(np.hypot(p[:, 0], p[:, 1]), 1.0, rtol=0, atol=4e-16)
    # the speed is not constant, but the tangent is perpendicular to the radius
    d = c.derivative(t, 1)
    np.testing.assert_allclose((p * d).sum(axis=1), 0.0, atol=1e-14)


def test_bezier_closed_form():
    """Degree 3 with 4 points and clamped knots is a Bernstein (Bezier) curve."""
    P = np.array([[0, 0, 0], [1, 2, 0], [3, 2, 1], [4, 0, 2]], float)
    c = bsolid.BSplineCurve(P)
    t = np.linspace(0, 1, 101)
    B = np.stack([(1 - t) ** 3, 3 * t * (1 - t) ** 2, 3 * t * t * (1 - t), t**3], axis=1)
    np.testing.assert_allclose(c.evaluate(t), B @ P, rtol=0, atol=1e-15 * 4)
    dB = np.stack([-3 * (1 - t) ** 2, 3 * (1 - t) ** 2 - 6 * t * (1 - t), 6 * t * (1 - t) - 3 * t * t, 3 * t * t], axis=1)
    np.testing.assert_allclose(c.derivative(t), dB @ P, rtol=0, atol=1e-13)


def test_trilinear_solid_is_the_identity_map():
    g = np.array([0.0, 1.0])
    pts = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1)
    s = bsolid.BSplineSolid(pts)
    assert s.degree == (1, 1, 1)
    x = np.random.default_rng(0).uniform(0, 1, (100, 3))
    np.testing.assert_allclose(s.evaluate(x), x, atol=1e-15)
    np.testing.assert_allclose(s.jacobian(x), np.broadcast_to(np.eye(3), (100, 3, 3)), atol=1e-15)


# ----- properties -------------------------------------------------------


@given(splines(rational=False), st.integers(0, 2**32 - 1))
def test_unit_weights_equal_the_polynomial_spline(s, seed):
    cls = type(s)
    nd = s._NDIR
    ones = np.ones(s.shape)
    knots = [s.knots] if nd == 1 else list(s.knots)
    # closed directions store the wrapped knots; rebuild with the same options
    kn = [None if c else list(k) for k, c in zip(knots, [s.closed] if nd == 1 else s.closed)]
    r = cls(s.control_points, degree=s.degree, knots=kn, weights=ones, closed=s.closed)
    assert r.rational and not s.rational
    x = random_params(s, 40, seed)
    x = x if nd > 1 else x[:, 0]
    np.testing.assert_allclose(r.evaluate(x), s.evaluate(x), rtol=0, atol=1e-14 * scale(s))
    np.testing.assert_allclose(r.jacobian(x), s.jacobian(x), rtol=0, atol=1e-12 * max(1, np.abs(s.jacobian(x)).max()))


@given(splines(), st.integers(0, 2**32 - 1))
def test_affine_invariance(s, seed):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(s.dim, s.dim))
    b = rng.normal(size=s.dim)
    cls, nd = type(s), s._NDIR
    knots = [s.knots] if nd == 1 else list(s.knots)
    kn = [None if c else list(k) for k, c in zip(knots, [s.closed] if nd == 1 else s.closed)]
    t = cls(s.control_points @ A.T + b, degree=s.degree, knots=kn, weights=s.weights, closed=s.closed)
    x = random_params(s, 40, seed)
    x = x if nd > 1 else x[:, 0]
    want = s.evaluate(x) @ A.T + b
    np.testing.assert_allclose(t.evaluate(x), want, rtol=0, atol=1e-12 * scale(s) * max(1, np.abs(A).sum()))


@given(splines(closed=False), st.integers(0, 2**32 - 1))
def test_grid_equals_scattered(s, seed):
    rng = np.random.default_rng(seed)
    nd = s._NDIR
    doms = [s.domain] if nd == 1 else s.domain
    grids = [np.sort(np.concatenate([[lo, hi], rng.uniform(lo, hi, 4)])) for lo, hi in doms]
    G = s.evaluate_grid(*grids)
    assert G.shape == tuple(len(g) for g in grids) + (s.dim,)
    mesh = np.stack(np.meshgrid(*grids, indexing="ij"), axis=-1).reshape(-1, nd)
    flat = s.evaluate(mesh if nd > 1 else mesh[:, 0])
    np.testing.assert_allclose(G.reshape(-1, s.dim), flat, rtol=0, atol=1e-13 * scale(s))
    # derivatives on a grid too
    nu = [int(k) for k in rng.integers(0, 2, nd)]
    Gd = s.evaluate_grid(*grids, deriv=nu)
    fd = s.derivative(mesh if nd > 1 else mesh[:, 0], nu if nd > 1 else nu[0])
    np.testing.assert_allclose(Gd.reshape(-1, s.dim), fd, rtol=0, atol=1e-12 * max(1, np.abs(fd).max()))


@given(splines(), st.integers(0, 2**32 - 1))
def test_jacobian_is_the_first_derivatives(s, seed):
    nd = s._NDIR
    x = random_params(s, 20, seed)
    xx = x if nd > 1 else x[:, 0]
    J = s.jacobian(xx)
    assert J.shape == (len(x), s.dim, nd)
    for d in range(nd):
        nu = [0] * nd
        nu[d] = 1
        # equal up to rounding: the two paths compute the basis with A2.2 or A2.3
        want = s.derivative(xx, nu if nd > 1 else 1)
        np.testing.assert_allclose(J[:, :, d], want, rtol=0, atol=1e-14 * max(1.0, np.abs(want).max()))


@given(splines(max_degree=3), st.integers(0, 2**32 - 1))
def test_derivatives_against_central_differences(s, seed):
    """First and second derivatives (also mixed) against central differences of the
    next lower order, away from knots where derivatives may jump."""
    nd = s._NDIR
    doms = [s.domain] if nd == 1 else s.domain
    knots = [s.knots] if nd == 1 else s.knots
    rng = np.random.default_rng(seed)
    x = random_params(s, 30, seed)[2:]
    hs = np.array([1e-5 * (hi - lo) for lo, hi in doms])
    keep = np.ones(len(x), bool)
    for d in range(nd):
        keep &= np.min(np.abs(x[:, d, None] - np.asarray(knots[d])[None, :]), axis=1) > 10 * hs[d]
    x = x[keep]
    if len(x) == 0:
        return
    lower = [int(k) for k in rng.integers(0, 2, nd)]
    d = int(rng.integers(0, nd))
    upper = list(lower)
    upper[d] += 1
    e = np.zeros(nd)
    e[d] = hs[d]
    f = lambda p, nu: s.derivative(p if nd > 1 else p[:, 0], nu if nd > 1 else nu[0])
    want = (f(x + e, lower) - f(x - e, lower)) / (2 * hs[d])
    got = f(x, upper)
    mag = max(1.0, np.abs(got).max())
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-5 * mag)


@given(splines(closed=False))
def test_clamped_ends_interpolate_the_corner_control_points(s):
    nd = s._NDIR
    knots = [s.knots] if nd == 1 else s.knots
    degs = [s.degree] if nd == 1 else s.degree
    clamped = [k[0] == k[p] and k[-1] == k[-1 - p] for k, p in zip(knots, degs)]
    doms = [s.domain] if nd == 1 else s.domain
    cp = s.control_points
    for corner in np.ndindex(*(2,) * nd):
        if not all(clamped[d] for d in range(nd)):
            continue
        x = np.array([doms[d][c] for d, c in enumerate(corner)])
        idx = tuple(0 if c == 0 else -1 for c in corner)
        got = s.evaluate(x[None] if nd > 1 else x)
        np.testing.assert_allclose(got.reshape(-1), cp[idx], rtol=0, atol=1e-14 * scale(s))


@given(splines(closed=True, max_degree=3))
def test_closed_directions_are_periodic_to_degree_minus_one(s):
    """A closed direction joins its ends with C^(p-1) continuity (SplineClosed)."""
    nd = s._NDIR
    degs = [s.degree] if nd == 1 else s.degree
    doms = [s.domain] if nd == 1 else s.domain
    mid = np.array([(lo + hi) / 2 for lo, hi in doms])
    for d in range(nd):
        assert doms[d] == (0.0, 1.0)
        a, b = mid.copy(), mid.copy()
        a[d], b[d] = 0.0, 1.0
        for k in range(degs[d]):
            nu = [0] * nd
            nu[d] = k
            f = lambda p: s.derivative(p[None] if nd > 1 else p[:1], nu if nd > 1 else k)
            va, vb = f(a), f(b)
            np.testing.assert_allclose(va, vb, rtol=0, atol=1e-11 * max(1, np.abs(va).max()))


# ----- API --------------------------------------------------------------


def test_defaults_follow_mathematica():
    c = bsolid.BSplineCurve(np.zeros((6, 2)))
    assert c.degree == 3 and c.weights is None and c.closed is False
    np.testing.assert_array_equal(c.knots, [0, 0, 0, 0, 1 / 3, 2 / 3, 1, 1, 1, 1])
    assert bsolid.BSplineCurve(np.zeros((3, 2))).degree == 2  # lowered to n - 1
    s = bsolid.BSplineSolid(np.zeros((2, 5, 4, 3)))
    assert s.degree == (1, 3, 3)
    # degree inferred from knots
    s = bsolid.BSplineSurface(np.zeros((4, 3, 3)), knots=[[0, 0, 1, 2, 3, 3], None])
    assert s.degree == (1, 2)
    c = bsolid.BSplineCurve(np.zeros((4, 2)), closed=True, knots=bsolid.knots.periodic_uniform(4, 2))
    assert c.degree == 2


def test_knots_are_stored_as_given():
    k = [10.0, 10.0, 10.0, 10.5, 12.25, 12.25, 12.25]
    c = bsolid.BSplineCurve(np.zeros((4, 3)), degree=2, knots=k)
    assert c.knots.tolist() == k and c.domain == (10.0, 12.25)


def test_per_direction_options():
    s = bsolid.BSplineSolid(np.zeros((4, 4, 4, 3)), degree=(1, 2, 3), closed=(True, False, False))
    assert s.degree == (1, 2, 3) and s.closed == (True, False, False)
    assert len(s.knots[0]) == 4 + 2 * 1 + 1 and len(s.knots[1]) == 4 + 2 + 1


def test_immutable_and_read_only_arrays():
    s = bsolid.BSplineSolid(np.zeros((2, 2, 2, 3)))
    with pytest.raises(AttributeError):
        s.degree = 3
    with pytest.raises(AttributeError):
        s.foo = 1
    with pytest.raises(ValueError):
        s.control_points[0, 0, 0, 0] = 1.0
    with pytest.raises(ValueError):
        s.knots[0][0] = 1.0


def test_input_arrays_are_copied():
    cp = np.zeros((3, 2))
    c = bsolid.BSplineCurve(cp)
    cp[0, 0] = 5.0
    assert c.control_points[0, 0] == 0.0


def test_pickle_and_equality():
    s = bsolid.BSplineSolid(np.random.default_rng(0).normal(size=(3, 4, 3, 3)), weights=np.full((3, 4, 3), 2.0), closed=(False, True, False))
    r = pickle.loads(pickle.dumps(s))
    assert r == s and r is not s
    np.testing.assert_array_equal(r(0.3, 0.2, 0.1), s(0.3, 0.2, 0.1))


def test_call_broadcasts():
    s = bsolid.BSplineSolid(np.random.default_rng(1).normal(size=(3, 3, 3, 3)))
    out = s(np.linspace(0, 1, 4)[:, None], 0.5, np.linspace(0, 1, 5))
    assert out.shape == (4, 5, 3)
    np.testing.assert_array_equal(out[2, 3], s.evaluate([[np.linspace(0, 1, 4)[2], 0.5, 0.75]])[0])
    assert s(0.1, 0.2, 0.3).shape == (3,)
    c = bsolid.BSplineCurve([[0, 0], [1, 1], [2, 0]])
    assert c(np.zeros((2, 3))).shape == (2, 3, 2)


def test_evaluate_keeps_leading_shape():
    s = bsolid.BSplineSurface(np.random.default_rng(2).normal(size=(3, 3, 3)))
    p = np.random.default_rng(3).uniform(0, 1, (4, 5, 2))
    assert s.evaluate(p).shape == (4, 5, 3)
    assert s.jacobian(p).shape == (4, 5, 3, 2)
    assert s.evaluate(np.zeros((0, 2))).shape == (0, 3)


def test_large_input_is_parallel_and_correct():
    """More points than one parallel chunk: the chunked result equals point-by-point pieces."""
    s = bsolid.BSplineSolid(np.random.default_rng(4).normal(size=(6, 6, 6, 3)), weights=np.random.default_rng(5).uniform(0.5, 2, (6, 6, 6)))
    x = np.random.default_rng(6).uniform(0, 1, (20000, 3))
    full = s.evaluate(x)
    parts = np.concatenate([s.evaluate(x[i:i + 777]) for i in range(0, len(x), 777)])
    np.testing.assert_array_equal(full, parts)


def test_repr():
    s = bsolid.BSplineSolid(np.zeros((3, 4, 5, 3)), closed=(False, True, False), weights=np.ones((3, 4, 5)))
    assert repr(s) == (
        "BSplineSolid(shape=(3, 4, 5), dim=3, degree=(2, 3, 3), domain=[0, 1] x [0, 1] x [0, 1], "
        "rational, closed=(False, True, False))"
    )
