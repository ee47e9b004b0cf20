"""Derivative orders above the degree cost nothing (issue 10, item 3).

A polynomial spline's derivative of an order above the degree in some
direction is identically zero. A rational one's is not, but only the
homogeneous derivatives up to the degree are non-zero, so the quotient rule
needs at most ``prod(degree + 1)`` terms per multi-index. Before the fix the
rule's table held every pair of the box ``0..=deriv``: order (32, 32, 32) of a
5 x 5 x 5 quadratic NURBS took 55 s and 6.2 GB for one point.
"""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap
from fractions import Fraction

import numpy as np
import pytest

import bsolid

BEZIER2 = [0.0, 0.0, 0.0, 1.0, 1.0, 1.0]


def _separable(alpha, beta, gamma, xs, ys, zs):
    """A quadratic Bezier solid with weights alpha_i beta_j gamma_k and control
    points (x_i, y_j, z_k): it is (X(u), Y(v), Z(w)), each a rational quadratic."""
    w = np.einsum("i,j,k->ijk", alpha, beta, gamma)
    P = np.stack(np.meshgrid(xs, ys, zs, indexing="ij"), axis=-1)
    return bsolid.BSplineSolid(P, degree=(2, 2, 2), knots=[BEZIER2] * 3, weights=w)


def _rational_1d_derivatives(weights, coords, t, n):
    """X(t), X'(t), ..., X^(n)(t) of the rational quadratic Bezier function
    sum B_i w_i x_i / sum B_i w_i, exactly (Fractions), by the quotient rule
    D X^(k) = N^(k) - sum_{j=1..min(k,2)} C(k, j) D^(j) X^(k-j)."""
    t = Fraction(t)
    w = [Fraction(x) for x in weights]
    x = [Fraction(c) for c in coords]
    # Bernstein polynomials of degree 2 and their derivatives at t
    b = [(1 - t) ** 2, 2 * t * (1 - t), t * t]
    db = [-2 * (1 - t), 2 - 4 * t, 2 * t]
    ddb = [Fraction(2), Fraction(-4), Fraction(2)]
    num = [sum(bi * wi * xi for bi, wi, xi in zip(bb, w, x)) for bb in (b, db, ddb)]
    den = [sum(bi * wi for bi, wi in zip(bb, w)) for bb in (b, db, ddb)]
    out = []
    for k in range(n + 1):
        v = num[k] if k <= 2 else Fraction(0)
        for j in range(1, min(k, 2) + 1):
            v -= math.comb(k, j) * den[j] * out[k - j]
        out.append(v / den[0])
    return out


@pytest.mark.parametrize("order", [3, 8, 16, 32])
def test_rational_derivative_above_the_degree_equals_the_exact_quotient_rule(order):
    alpha, beta, gamma = [1.0, 0.7, 1.3], [0.9, 1.6, 1.1], [1.2, 0.8, 1.0]
    xs, ys, zs = [0.0, 1.0, 3.0], [-1.0, 0.5, 2.0], [0.25, 1.0, 1.5]
    s = _separable(alpha, beta, gamma, xs, ys, zs)
    u, v, w = 0.3, 0.45, 0.6
    for d, (wt, cs, t) in enumerate([(alpha, xs, u), (beta, ys, v), (gamma, zs, w)]):
        deriv = [0, 0, 0]
        deriv[d] = order
        got = s.derivative([[u, v, w]], deriv)[0]
        want = float(_rational_1d_derivatives(wt, cs, t, order)[order])
        # the other two coordinates do not depend on this parameter: zero
        assert abs(got[d] - want) <= 1e-12 * abs(want), (deriv, got, want)
        others = [got[e] for e in range(3) if e != d]
        assert max(map(abs, others)) <= 1e-12 * abs(want), (deriv, got)


def test_polynomial_derivative_above_the_degree_is_exactly_zero():
    rng = np.random.default_rng(11)
    P = rng.normal(size=(5, 4, 6, 3))
    s = bsolid.BSplineSolid(P, degree=(2, 3, 1))
    uvw = rng.uniform(0, 1, (7, 3))
    for deriv in [(3, 0, 0), (0, 4, 0), (0, 0, 2), (32, 32, 32), (1, 1, 5)]:
        out = s.derivative(uvw, deriv)
        assert out.shape == (7, 3) and np.array_equal(out, np.zeros((7, 3)))
        assert not np.signbit(out).any()
        grid = s.evaluate_grid([0.1, 0.9], [0.5], [0.0, 1.0], deriv=deriv)
        assert np.array_equal(grid, np.zeros((2, 1, 2, 3)))


_PROBE = textwrap.dedent(
    """
    import resource, sys
    resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))  # 1 GiB of address space
    import numpy as np, bsolid
    rng = np.random.default_rng(0)
    kn = [0, 0, 0, 1 / 3, 2 / 3, 1, 1, 1]
    s = bsolid.BSplineSolid(rng.normal(size=(5, 5, 5, 3)), degree=(2, 2, 2), knots=[kn] * 3,
                            weights=rng.uniform(0.5, 2.0, (5, 5, 5)))
    d = s.derivative([[0.3, 0.4, 0.5], [0.9, 0.1, 0.6]], (32, 32, 32))
    g = s.evaluate_grid([0.3, 0.9], [0.4, 0.1], [0.5, 0.6], deriv=(32, 32, 32))
    assert np.isfinite(d).all() and np.isfinite(g).all()
    assert np.allclose(g[0, 0, 0], d[0], rtol=1e-9, atol=0) and np.allclose(g[1, 1, 1], d[1], rtol=1e-9, atol=0)
    print("ok")
    """
)


def test_rational_derivative_of_order_32_fits_in_little_memory():
    """Order (32, 32, 32) of a 5 x 5 x 5 quadratic NURBS, at two points and on a
    2 x 2 x 2 grid, in a subprocess limited to 1 GiB of address space (the
    quotient-rule table alone took 6.2 GB before)."""
    r = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr[-2000:]
