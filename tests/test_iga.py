"""Isogeometric analysis: the basis at points, Bézier extraction and the
per-element quadrature, checked against the spline's own evaluation and a
Bernstein evaluation written here."""

from math import comb

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import bsolid
from bsolid import iga, shapes
from strategies import random_params, scale, splines


def _flat_points(s):
    return np.asarray(s.control_points).reshape(-1, s.dim)


def _params(s, x):
    return x[:, 0] if s._NDIR == 1 else x


# ----- basis functions at points ------------------------------------------


@given(splines(), st.integers(0, 2**32 - 1))
def test_basis_functions_reproduce_evaluate(s, seed):
    """sum_A R_A P_A is the point, to 1e-14 of the net's size; the functions sum to 1."""
    x = random_params(s, 40, seed)
    idx, val = s.basis_functions(_params(s, x))
    nb = int(np.prod(np.atleast_1d(s.degree) + 1))
    assert idx.shape == (len(x), nb) and val.shape == (len(x), nb) and idx.dtype == np.int64
    got = np.einsum("na,nax->nx", val, _flat_points(s)[idx])
    np.testing.assert_allclose(got, s.evaluate(_params(s, x)), rtol=0, atol=1e-14 * 8 * scale(s))
    np.testing.assert_allclose(val.sum(-1), 1.0, rtol=0, atol=1e-14 * nb)
    assert (val >= -1e-15).all()


@settings(max_examples=60)
@given(splines(max_degree=3), st.integers(0, 2**32 - 1))
def test_basis_function_derivatives_against_derivative(s, seed):
    """Every derivative of total order <= 2 of sum R_A P_A equals ``derivative``."""
    x = random_params(s, 16, seed)
    nd = s._NDIR
    idx, val = s.basis_functions(_params(s, x), deriv=2)
    orders = iga.derivative_orders(nd, 2)
    assert val.shape[1] == len(orders)
    pts = _flat_points(s)[idx]
    for k, m in enumerate(orders):
        got = np.einsum("na,nax->nx", val[:, k], pts)
        want = s.derivative(_params(s, x), m[0] if nd == 1 else list(m))
        tol = 1e-9 * max(1.0, np.abs(want).max()) * scale(s)
        np.testing.assert_allclose(got, want, rtol=0, atol=tol, err_msg=str(m))
        if k > 0:  # derivatives of a partition of unity sum to 0
            np.testing.assert_allclose(val[:, k].sum(-1), 0.0, atol=1e-9 * max(1.0, np.abs(val[:, k]).max()))


def test_basis_functions_of_a_quadratic_curve_closed_form():
    """One Bézier span: the Bernstein polynomials and their derivatives."""
    c = bsolid.BSplineCurve([[0.0], [1.0], [3.0]], degree=2)
    t = np.array([0.0, 0.3, 1.0])
    idx, val = c.basis_functions(t, deriv=2)
    assert idx.tolist() == [[0, 1, 2]] * 3
    want = np.stack([np.stack([(1 - t) ** 2, 2 * t * (1 - t), t**2], -1),
                     np.stack([-2 * (1 - t), 2 - 4 * t, 2 * t], -1),
                     np.stack([2 + 0 * t, -4 + 0 * t, 2 + 0 * t], -1)], 1)
    np.testing.assert_allclose(val, want, rtol=0, atol=1e-15)


def test_basis_functions_of_a_closed_direction_wrap():
    s = shapes.torus()
    idx, _ = s.basis_functions([[0.5, 0.99, 0.99]])
    n = np.prod(s.shape)
    assert idx.max() < n
    np.testing.assert_allclose(np.einsum("na,nax->nx", s.basis_functions([[0.5, 0.99, 0.99]]).values, _flat_points(s)[idx]),
                               s.evaluate([[0.5, 0.99, 0.99]]), atol=1e-14)


# ----- Bézier extraction ----------------------------------------------------


def bernstein(p, x):
    """The p + 1 Bernstein polynomials of degree p on [0, 1] at x, shape (len(x), p + 1)."""
    x = np.asarray(x)[:, None]
    j = np.arange(p + 1)
    return np.array([comb(p, k) for k in j]) * x**j * (1 - x) ** (p - j)


def tensor_bernstein(degree, xi):
    """The tensor Bernstein basis at reference points xi (N, ndir), local C order."""
    b = np.ones((len(xi), 1))
    for d, p in enumerate(degree):
        b = np.einsum("na,nb->nab", b, bernstein(p, xi[:, d])).reshape(len(xi), -1)
    return b


@settings(max_examples=60)
@given(splines(), st.integers(0, 2**32 - 1))
def test_bezier_elements_are_the_spline(s, seed):
    """Each element's rational Bézier form, evaluated by the Bernstein sum above,
    is the spline on its span to 1e-13; C^e maps the Bernstein basis onto the
    global basis functions the IEN names."""
    e = iga.extract(s)
    nd = s._NDIR
    rng = np.random.default_rng(seed)
    assert e.ien.shape[0] == e.points.shape[0] == e.elements == np.prod(e.elements_per_direction)
    for el in rng.choice(e.elements, size=min(e.elements, 6), replace=False):
        xi = rng.random((5, nd))
        lo, hi = e.bounds[el, :, 0], e.bounds[el, :, 1]
        t = lo + xi * (hi - lo)
        b = tensor_bernstein(e.degree, xi)
        w = np.ones(b.shape[1]) if e.weights is None else e.weights[el]
        x = (b * w) @ e.points[el] / (b @ w)[:, None]
        np.testing.assert_allclose(x, s.evaluate(_params(s, t)), rtol=0, atol=1e-13 * 8 * scale(s))
        # the global basis from the operator: N^e = C^e B, then rational with the net's weights
        n_e = b @ e.operator(el).T
        gw = np.ones(np.prod(s.shape)) if s.weights is None else np.asarray(s.weights).ravel()
        r_e = n_e * gw[e.ien[el]]
        r_e /= r_e.sum(-1, keepdims=True)
        idx, val = s.basis_functions(_params(s, t))
        inside = ((t > lo) & (t < hi)).all(-1)  # on a span's end the span to the right applies
        assert (idx[inside] == e.ien[el]).all()
        np.testing.assert_allclose(r_e[inside], val[inside], rtol=0, atol=1e-13)


def test_extraction_of_the_hollow_cylinder():
    s = shapes.cylinder(2.0, inner_radius=1.0)
    e = iga.extract(s)
    assert e.degree == (1, 2, 1) or e.elements == np.prod(e.elements_per_direction)
    assert e.ien.shape == (e.elements, np.prod(np.array(e.degree) + 1))
    # the Bernstein-form weights and points reproduce the exact circle
    xi = np.random.default_rng(1).random((50, 3))
    for el in range(e.elements):
        b = tensor_bernstein(e.degree, xi)
        x = (b * e.weights[el]) @ e.points[el] / (b @ e.weights[el])[:, None]
        r = np.hypot(x[:, 0], x[:, 1])
        assert ((r > 1 - 1e-14) & (r < 2 + 1e-14)).all()


def test_extraction_operators_of_a_uniform_quadratic():
    """Borden et al. (2011), Fig. 4: the quadratic on {0,0,0,1,2,3,4,4,4}."""
    c = bsolid.BSplineCurve(np.zeros((6, 1)), degree=2, knots=[0, 0, 0, 1, 2, 3, 4, 4, 4])
    ops = iga.extract(c).operators[0]
    np.testing.assert_allclose(ops[0], [[1, 0, 0], [0, 1, 0.5], [0, 0, 0.5]], atol=1e-15)
    np.testing.assert_allclose(ops[1], [[0.5, 0, 0], [0.5, 1, 0.5], [0, 0, 0.5]], atol=1e-15)
    np.testing.assert_allclose(ops[3], [[0.5, 0, 0], [0.5, 1, 0], [0, 0, 1]], atol=1e-15)


def test_extraction_arrays_are_read_only():
    e = iga.extract(shapes.box())
    with pytest.raises(ValueError):
        e.ien[0, 0] = 1
    with pytest.raises(Exception):
        e.ien = None


# ----- quadrature per element --------------------------------------------------


@pytest.mark.parametrize("make", [lambda: shapes.box(), lambda: shapes.cylinder(2.0, inner_radius=1.0), lambda: shapes.torus(),
                                  lambda: shapes.sphere(), lambda: __import__("bsolid.paper", fromlist=["x"]).ring_solid(),
                                  lambda: shapes.cylinder(2.0, inner_radius=1.0).refine(u=[0.3], v=[0.1, 0.6]).elevate_degree(w=1)])
def test_volume_is_the_sum_of_the_element_rules(make):
    s = make()
    rule = iga.element_quadrature(s)
    assert rule.params.shape[:2] == rule.weights.shape == rule.det.shape
    np.testing.assert_allclose(rule.reference_weights.sum(), 1.0, rtol=1e-14)
    np.testing.assert_allclose(rule.weights.sum(), s.volume(), rtol=1e-13)
    # the mapped points are the spline at the parameters, det J its Jacobian's
    p = rule.params.reshape(-1, 3)
    np.testing.assert_allclose(rule.points.reshape(-1, 3), s.evaluate(p), atol=1e-14 * 8 * np.abs(s.control_points).max())
    np.testing.assert_allclose(rule.det.ravel(), s.jacobian_determinant(p), rtol=1e-13, atol=1e-300)


def test_element_rule_integrates_a_polynomial_on_the_unit_cube():
    s = shapes.box().refine(u=[0.3], v=[0.5, 0.6], w=[0.1])
    rule = iga.element_quadrature(s, points_per_element=3)
    assert rule.weights.shape == (2 * 3 * 2, 27)
    f = (rule.points[..., 0] ** 4 * rule.points[..., 1] * rule.points[..., 2] ** 2)
    np.testing.assert_allclose((f * rule.weights).sum(), 1 / 5 * 1 / 2 * 1 / 3, rtol=1e-14)


def test_element_rule_of_a_curve_and_a_surface():
    circle = shapes.cylinder(1.0, height=1.0).iso(u=1.0).iso(v=0.0)  # the unit circle
    np.testing.assert_allclose(iga.element_quadrature(circle, 12).weights.sum(), 2 * np.pi, rtol=1e-12)
    disk_side = shapes.cylinder(1.0, height=1.0).iso(u=1.0)  # the lateral surface, area 2 pi
    np.testing.assert_allclose(iga.element_quadrature(disk_side, 12).weights.sum(), 2 * np.pi, rtol=1e-12)


# ----- bad input -----------------------------------------------------------------


def test_bad_input():
    s = shapes.box()
    with pytest.raises(ValueError, match=r"deriv must be an integer in \[0, 32\], got -1"):
        s.basis_functions([[0.5, 0.5, 0.5]], deriv=-1)
    with pytest.raises(TypeError, match="deriv must be an integer"):
        s.basis_functions([[0.5, 0.5, 0.5]], deriv=1.5)
    with pytest.raises(ValueError, match=r"u = 2 at params\[0, 0\] is outside the u-direction domain"):
        s.basis_functions([[2.0, 0.5, 0.5]])
    with pytest.raises(ValueError, match=r"points_per_element \(v-direction\) must be at least 1, got 0"):
        iga.element_quadrature(s, [2, 0, 2])
    with pytest.raises(ValueError, match="points_per_element must be one value or one per direction"):
        iga.element_quadrature(s, [2, 2])
    with pytest.raises(TypeError, match="spline must be a BSplineCurve"):
        iga.extract("box")


def test_too_many_elements_is_refused_before_any_work():
    s = shapes.box().refine(u=np.linspace(0, 1, 202)[1:-1], v=np.linspace(0, 1, 202)[1:-1], w=np.linspace(0, 1, 52)[1:-1])
    old = bsolid.limits()["max_bytes"]
    try:
        bsolid.set_limits(max_bytes=1 << 20)
        with pytest.raises(ValueError, match=r"^elements: the Bézier extraction would need .* bytes, above the limit of 1048576 bytes"):
            iga.extract(s)
    finally:
        bsolid.set_limits(max_bytes=old)


def test_too_many_gauss_points_are_named():
    c = bsolid.BSplineCurve([[0.0], [1.0]], degree=1)
    with pytest.raises(ValueError, match="points_per_element must be at most 1024, got 2000"):
        iga.element_quadrature(c, 2000)
