"""The paper's examples: same geometry as the paper's own formulas (In[18],
In[29]), closed forms where the data allow one, and the demo summary."""

from fractions import Fraction

import numpy as np
import pytest

import bsolid
from bsolid import paper

EXAMPLES = {
    "curve_2d": paper.curve_2d,
    "curve_3d": paper.curve_3d,
    "random_surface": paper.random_surface,
    "ring_surface": paper.ring_surface,
    "ring_solid": paper.ring_solid,
    "first_example": paper.first_example,
    "nurbs_example": paper.nurbs_example,
}


@pytest.mark.parametrize("name", EXAMPLES)
def test_tensor_evaluator_equals_the_papers_sum_formula(name):
    s = EXAMPLES[name]()
    nd = s._NDIR
    doms = [s.domain] if nd == 1 else s.domain
    rng = np.random.default_rng(7)
    x = np.stack([rng.uniform(lo, hi, 300) for lo, hi in doms], axis=-1)
    x[0] = [lo for lo, _ in doms]
    x[1] = [hi for _, hi in doms]
    got = s.evaluate(x if nd > 1 else x[:, 0])
    np.testing.assert_allclose(got, paper.explicit_sum(s, x), rtol=0, atol=1e-14 * max(1, np.abs(s.control_points).max()))


def test_fig1_basis_values():
    # BSplineBasis[{2, {0,0,0,1,2,3,3,3}}, 2, t] at t = 0, 1/2, ..., 3
    got = bsolid.basis(2, paper.BASIS_KNOTS, 2, np.arange(7) / 2)
    np.testing.assert_array_equal(got, [0, 0.125, 0.5, 0.75, 0.5, 0.125, 0])


def test_ring_surface_geometry():
    s = paper.ring_surface()
    grid = paper.sample(s, paper.RING_SURFACE_PLOT_POINTS)
    assert grid.shape == (35, 5, 2)
    pts = grid.reshape(-1, 2)
    # the outer ring runs along x = +-2, y = +-2 where three control points are collinear
    np.testing.assert_array_equal(pts.min(axis=0), [-2, -2])
    np.testing.assert_array_equal(pts.max(axis=0), [2, 2])
    # the first and last control rows coincide, so the ring closes: r(0, v) = r(7, v)
    v = np.linspace(0, 1, 9)
    np.testing.assert_allclose(s(0.0, v), s(7.0, v), atol=1e-15)
    # a quadratic spline on uniform knots passes through the midpoints of the control legs:
    # at u = 1 the outer edge is halfway between (-2, -2) and (0, -2)
    np.testing.assert_allclose(s(1.0, 0.0), [-1.0, -2.0], atol=1e-15)


def test_ring_solid_is_the_ring_extruded():
    s = paper.ring_solid()
    flat = paper.ring_surface()
    rng = np.random.default_rng(3)
    u, v, w = rng.uniform(0, 1, 50), rng.uniform(0, 7, 50), rng.uniform(0, 1, 50)
    p = s(u, v, w)
    # axis 0 carries z = 0, 1, 2 on clamped quadratic knots: z = 2u exactly (linear precision)
    np.testing.assert_allclose(p[:, 2], 2 * u, atol=1e-15)
    np.testing.assert_allclose(p[:, :2], flat(v, w), atol=1e-15)
    grid = paper.sample(s, paper.RING_SOLID_PLOT_POINTS)
    assert grid.shape == (5, 35, 5, 3)
    np.testing.assert_array_equal(grid.reshape(-1, 3).min(axis=0), [-2, -2, 0])
    np.testing.assert_array_equal(grid.reshape(-1, 3).max(axis=0), [2, 2, 2])


def _centre_value(w1):
    """y of the first example at u = v = w = 1/2, exactly: on knots {0,0,0,1/3,2/3,1,1,1}
    the non-zero quadratic basis values at 1/2 are 1/8, 3/4, 1/8 (Piegl & Tiller Ex. 2.3),
    for control indices 1, 2, 3, whose u and v coordinates are -1/2, 0, 1/2."""
    N = [Fraction(1, 8), Fraction(3, 4), Fraction(1, 8)]
    g = [Fraction(-1, 2), Fraction(0), Fraction(1, 2)]
    h = [Fraction(w1[i + 1]) for i in range(3)]
    num = sum(N[i] * h[i] * N[j] * h[j] / (1 + g[i] ** 2 + g[j] ** 2) for i in range(3) for j in range(3))
    den = sum(N[i] * h[i] for i in range(3)) ** 2
    return num / den


def test_first_example_closed_forms():
    s = paper.first_example()
    pts = paper.first_example_points()
    assert pts.shape == (5, 5, 5, 3)
    np.testing.assert_array_equal(s(0, 0, 0), [-1, 1 / 3, 1 / 3])
    np.testing.assert_array_equal(s(1, 1, 1), [1, 1 / 3, 1 / 3])
    c = s(0.5, 0.5, 0.5)
    assert abs(c[0]) <= 1e-16
    assert abs(c[1] - float(_centre_value([1, 1, 1, 1, 1]))) <= 8 * np.finfo(float).eps
    assert abs(c[2] - float(_centre_value([1, 1, 1, 1, 1]))) <= 8 * np.finfo(float).eps


def test_nurbs_example_closed_forms_and_symmetry():
    s = paper.nurbs_example()
    c = s(0.5, 0.5, 0.5)
    assert abs(c[1] - float(_centre_value([1, 1, 0.25, 1, 1]))) <= 8 * np.finfo(float).eps
    rng = np.random.default_rng(11)
    u, v, w = rng.uniform(0, 1, (3, 100))
    a, b = s(u, v, w), s(1 - u, v, w)
    # x is odd in u - 1/2 and depends on u only (the weights are separable); y, z are even
    np.testing.assert_allclose(a[:, 0], -b[:, 0], atol=1e-15)
    np.testing.assert_allclose(a[:, 1:], b[:, 1:], atol=1e-15)
    np.testing.assert_allclose(s(u, 0.3, 0.7)[:, 0], s(u, 0.9, 0.1)[:, 0], atol=1e-15)
    grid = paper.sample(s, paper.NURBS_PLOT_POINTS)
    assert grid.shape == (30, 10, 10, 3)
    lo, hi = grid.reshape(-1, 3).min(axis=0), grid.reshape(-1, 3).max(axis=0)
    np.testing.assert_allclose(lo, [-1, 1 / 3, 1 / 3], atol=1e-15)
    assert hi[0] == 1.0
    # the small middle weight pulls the solid away from the tall middle control points
    assert hi[1] < paper.sample(paper.first_example(), paper.NURBS_PLOT_POINTS).reshape(-1, 3)[:, 1].max()


def test_demo_summary_runs(capsys):
    assert paper.main() == 0
    out = capsys.readouterr().out
    assert "In[38]  NURBS solid" in out and "bounding box" in out
    errs = [float(line.rsplit(":", 1)[1]) for line in out.splitlines() if "paper's formula" in line]
    assert len(errs) == 7 and max(errs) < 1e-13
