"""Refinement, splitting, reversal, swaps, clamping, affine maps and
extraction: the geometry is unchanged, at random points of random valid
splines (hypothesis), to within 1e-12 of the model's size."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import bsolid
from strategies import random_params, scale, splines

TOL = 1e-12


def _ev(s, x):
    return s.evaluate(x if s._NDIR > 1 else x[:, 0])


def _same(a, b, x, ref):
    np.testing.assert_allclose(_ev(a, x), _ev(b, x), rtol=0, atol=TOL * scale(ref))


@given(splines(), st.integers(0, 2**32 - 1), st.data())
def test_insert_knot_keeps_geometry(s, seed, data):
    d = data.draw(st.integers(0, s._NDIR - 1))
    lo, hi = (s.domain if s._NDIR == 1 else s.domain[d])
    deg = s.degree if s._NDIR == 1 else s.degree[d]
    rng = np.random.default_rng(seed)
    value = float(rng.uniform(lo, hi)) if rng.random() < 0.7 else float((s.knots if s._NDIR == 1 else s.knots[d])[deg + 1])
    value = min(max(value, lo), hi)
    times = data.draw(st.integers(1, max(1, deg)))
    try:
        r = s.insert_knot(**{"uvw"[d]: value}, times=times)
    except ValueError as exc:
        assert "multiplicity" in str(exc) or "exceeds" in str(exc)
        return
    n_before = s.shape[d]
    assert r.shape[d] == n_before + times
    assert r.closed == s.closed
    x = random_params(s, 60, seed)
    _same(r, s, x, s)


@given(splines(), st.integers(0, 2**32 - 1), st.data())
def test_refine_many_knots_keeps_geometry(s, seed, data):
    d = data.draw(st.integers(0, s._NDIR - 1))
    lo, hi = (s.domain if s._NDIR == 1 else s.domain[d])
    rng = np.random.default_rng(seed)
    values = rng.uniform(lo, hi, data.draw(st.integers(0, 6)))
    r = s.refine(**{"uvw"[d]: values})
    assert r.shape[d] == s.shape[d] + len(values)
    _same(r, s, random_params(s, 60, seed), s)


@given(splines(max_degree=3), st.integers(0, 2**32 - 1), st.data())
def test_elevate_degree_keeps_geometry(s, seed, data):
    d = data.draw(st.integers(0, s._NDIR - 1))
    times = data.draw(st.integers(1, 2))
    deg = lambda z: z.degree if z._NDIR == 1 else z.degree[d]
    if deg(s) == 0 and s.shape[d] > 1:
        with pytest.raises(ValueError, match="piecewise-constant spline is discontinuous"):
            s.elevate_degree(**{"uvw"[d]: times})
        return
    r = s.elevate_degree(**{"uvw"[d]: times})
    assert deg(r) == deg(s) + times
    assert r.closed == s.closed
    _same(r, s, random_params(s, 60, seed), s)


@given(splines(), st.integers(0, 2**32 - 1))
def test_clamped_keeps_geometry(s, seed):
    r = s.clamped()
    assert not np.any(r.closed)
    _same(r, s, random_params(s, 60, seed), s)


@given(splines(), st.integers(0, 2**32 - 1), st.data())
def test_split_parts_reproduce_the_halves(s, seed, data):
    d = data.draw(st.integers(0, s._NDIR - 1))
    lo, hi = (s.domain if s._NDIR == 1 else s.domain[d])
    v = lo + (hi - lo) * data.draw(st.floats(0.05, 0.95))
    a, b = s.split(**{"uvw"[d]: v})
    x = random_params(s, 80, seed)
    left, right = x[x[:, d] <= v], x[x[:, d] >= v]
    _same(a, s, left, s)
    _same(b, s, right, s)
    # restrict is the same as splitting twice
    w = lo + (v - lo) / 2
    bounds = [None] * s._NDIR
    bounds[d] = (w, v)
    r = s.restrict(**{"uvw"[k]: b for k, b in enumerate(bounds) if b is not None})
    mid = x[(x[:, d] >= w) & (x[:, d] <= v)]
    _same(r, s, mid, s)


@given(splines(), st.integers(0, 2**32 - 1), st.data())
def test_reverse_and_swap(s, seed, data):
    d = data.draw(st.integers(0, s._NDIR - 1))
    lo, hi = (s.domain if s._NDIR == 1 else s.domain[d])
    r = s.reverse(**{"uvw"[d]: True})
    x = random_params(s, 50, seed)
    y = x.copy()
    y[:, d] = (lo + hi) - x[:, d]
    y[:, d] = np.clip(y[:, d], lo, hi)
    np.testing.assert_allclose(_ev(r, x), _ev(s, y), rtol=0, atol=1e-11 * scale(s))
    if s._NDIR > 1:
        e = data.draw(st.integers(0, s._NDIR - 1))
        t = s.swap(d, e)
        z = x.copy()
        z[:, [d, e]] = x[:, [e, d]]
        np.testing.assert_allclose(_ev(t, z), _ev(s, x), rtol=0, atol=TOL * scale(s))


@given(splines(), st.integers(0, 2**32 - 1))
def test_affine_maps_commute_with_evaluation(s, seed):
    rng = np.random.default_rng(seed)
    x = random_params(s, 40, seed)
    p = _ev(s, x)
    v = rng.normal(size=s.dim)
    np.testing.assert_allclose(_ev(s.translate(v), x), p + v, rtol=0, atol=TOL * scale(s))
    f = rng.uniform(0.5, 2, s.dim)
    c = rng.normal(size=s.dim)
    np.testing.assert_allclose(_ev(s.scale(f, center=c), x), c + f * (p - c), rtol=0, atol=TOL * scale(s) * 4)
    m = np.eye(s.dim + 1)
    m[:s.dim, :s.dim] = rng.normal(size=(s.dim, s.dim))
    m[:s.dim, s.dim] = v
    want = p @ m[:s.dim, :s.dim].T + v
    np.testing.assert_allclose(_ev(s.transform(m), x), want, rtol=0, atol=1e-11 * scale(s) * max(1, np.abs(m).sum()))


def test_rotation_about_an_axis():
    s = bsolid.BSplineCurve([[1, 0, 0], [1, 1, 0], [0, 1, 1]], weights=[1, 0.5, 2])
    r = s.rotate(np.pi / 2, axis=(0, 0, 1), center=(1, 0, 0))
    t = np.linspace(0, 1, 11)
    p = s.evaluate(t)
    q = np.stack([1 - (p[:, 1]), p[:, 0] - 1, p[:, 2]], axis=1)
    np.testing.assert_allclose(r.evaluate(t), q, atol=1e-15)
    planar = bsolid.BSplineCurve([[1, 0], [0, 1]]).rotate(np.pi)
    np.testing.assert_allclose(planar(0.0), [-1, 0], atol=1e-15)


@given(splines(ndir=3), st.integers(0, 2**32 - 1))
def test_boundary_faces_and_iso_agree_with_the_solid(s, seed):
    rng = np.random.default_rng(seed)
    faces = s.boundary()
    assert len(faces) == 6 and all(isinstance(f, bsolid.BSplineSurface) for f in faces)
    for k, f in enumerate(faces):
        d, end = divmod(k, 2)
        fixed = s.domain[d][end]
        others = [e for e in range(3) if e != d]
        a = np.stack([rng.uniform(*s.domain[e], 30) for e in others], axis=-1)
        full = np.insert(a, d, fixed, axis=1)
        np.testing.assert_allclose(f.evaluate(a), s.evaluate(full), rtol=0, atol=TOL * scale(s))
        assert f.closed == tuple(s.closed[e] for e in others)
    d = int(rng.integers(0, 3))
    v = float(rng.uniform(*s.domain[d]))
    iso = s.iso(**{"uvw"[d]: v})
    others = [e for e in range(3) if e != d]
    a = np.stack([rng.uniform(*s.domain[e], 30) for e in others], axis=-1)
    np.testing.assert_allclose(iso.evaluate(a), s.evaluate(np.insert(a, d, v, axis=1)), rtol=0, atol=TOL * scale(s))
    edges = s.edges()
    assert len(edges) == 12
    # edge 5 runs along v at (u, w) = (u1, w0)
    t = rng.uniform(*s.domain[1], 20)
    full = np.stack([np.full(20, s.domain[0][1]), t, np.full(20, s.domain[2][0])], axis=-1)
    np.testing.assert_allclose(edges[5].evaluate(t), s.evaluate(full), rtol=0, atol=TOL * scale(s))


def test_surface_boundary_order():
    s = bsolid.BSplineSurface(np.random.default_rng(0).normal(size=(4, 3, 3)))
    e = s.boundary()
    assert [type(c) for c in e] == [bsolid.BSplineCurve] * 4
    np.testing.assert_allclose(e[0](0.3), s(0.0, 0.3), atol=1e-15)
    np.testing.assert_allclose(e[3](0.3), s(0.3, 1.0), atol=1e-15)


@pytest.mark.parametrize(
    "call, exc, match",
    [
        (lambda s: s.insert_knot(x=0.5), TypeError, r"unexpected keyword argument 'x'"),
        (lambda s: s.insert_knot(0.5), TypeError, r"insert_knot\(\) of a BSplineSolid takes the direction as a keyword, e\.g\. insert_knot\(u=\.\.\.\); got a positional value 0\.5"),
        (lambda s: s.insert_knot(), TypeError, r"insert_knot\(\) needs one of u=, v=, w="),
        (lambda s: s.insert_knot(u=[0.2, 0.3]), TypeError, r"u must be one number, got shape \(2,\); use refine\(\) for several"),
        (lambda s: s.insert_knot(u=1.5), ValueError, r"u = 1.5 at value is outside the u-direction domain \[0, 1\]"),
        (lambda s: s.insert_knot(u=np.nan), ValueError, r"value must be finite, got NaN"),
        (lambda s: s.refine(u=[0.2, np.nan]), ValueError, r"values must be finite, got NaN at values\[1\]"),
        (lambda s: s.insert_knot(u=0.5, times=-1), ValueError, r"times must be at least 0, got -1"),
        (lambda s: s.insert_knot(u=0.5, times=2), ValueError, r"^times: u-direction knot 0.5 would have multiplicity 3 \(1 \+ 2 inserted\), but interior knots may repeat at most 2 times for degree 2$"),
        (lambda s: s.insert_knot(u=0.5, times=10**6), ValueError, r"^times: u-direction knot 0.5 would have multiplicity 1000001 \(1 \+ 1000000 inserted\)"),
        (lambda s: s.refine(v=[0.5, 0.25, 0.5]), ValueError, r"^values: v-direction knot 0.5 would have multiplicity 3 \(1 \+ 2 inserted\), but interior knots may repeat at most 2 times"),
        (lambda s: s.insert_knot(u=0.0), ValueError, r"times: u-direction knot 0 would have multiplicity 4 \(3 \+ 1 inserted\), but end knots may repeat at most 3 times for degree 2"),
        (lambda s: s.elevate_degree(v=-1), ValueError, r"times must be at least 0, got -1"),
        (lambda s: s.elevate_degree(), TypeError, r"elevate_degree\(\) needs one of u=, v=, w="),
        (lambda s: s.split(w=1.0), ValueError, r"value must lie strictly inside the w-direction domain \(0, 1\), got 1"),
        (lambda s: s.split(u=0.3, w=0.5), TypeError, r"split\(\) takes one direction at a time, got u=, w="),
        (lambda s: s.restrict(u=(0.5, 0.2)), ValueError, r"^domain: u-direction bounds must satisfy 0 <= lo < hi <= 1, got \(0.5, 0.2\)$"),
        (lambda s: s.restrict(u=(0.1, 0.2, 0.3)), ValueError, r"u must be a \(lo, hi\) pair, got shape \(3,\)"),
        (lambda s: s.iso(v=2.0), ValueError, r"v = 2 at value is outside the v-direction domain"),
        (lambda s: s.iso(u=0.5, v=0.5), TypeError, r"iso\(\) takes one direction at a time"),
        (lambda s: s.reverse(), TypeError, r"reverse\(\) needs one of u=, v=, w="),
        (lambda s: s.translate([1, 2]), ValueError, r"vector must have 3 components, got shape \(2,\)"),
        (lambda s: s.rotate(1.0, axis=(0, 0, 0)), ValueError, r"axis must be a non-zero vector"),
        (lambda s: s.transform(np.ones((4, 4))), ValueError, r"^matrix must be affine: its last row must be \(0, \.\.\., 0, 1\), got \(1, 1, 1, 1\) \(a projective map would change the weights\)$"),
        (lambda s: s.transform(np.eye(2)), ValueError, r"matrix must be 3 x 3 or 4 x 4 for points of dimension 3, got 2 x 2"),
    ],
)
def test_bad_input(call, exc, match):
    s = bsolid.BSplineSolid(np.random.default_rng(0).normal(size=(4, 4, 4, 3)), degree=2)
    with pytest.raises(exc, match=match):
        call(s)


def _curve():
    return bsolid.BSplineCurve(np.random.default_rng(1).normal(size=(6, 3)), degree=3, weights=[1, 2, 0.5, 1, 3, 1])


def test_a_curve_takes_the_value_alone():
    c = _curve()
    t = np.linspace(0, 1, 41)
    # 0.1's "u=" form is the same call
    assert c.insert_knot(0.5) == c.insert_knot(u=0.5)
    assert c.insert_knot(0.5, 2).knots.tolist() == c.insert_knot(u=0.5, times=2).knots.tolist()
    assert c.refine([0.2, 0.4]).shape == (8,)
    assert c.elevate_degree().degree == 4 and c.elevate_degree(2).degree == 5
    a, b = c.split(0.3)
    assert a.domain == (0.0, 0.3) and b.domain == (0.3, 1.0)
    assert c.restrict((0.2, 0.8)).domain == (0.2, 0.8)
    np.testing.assert_allclose(c.reverse()(t), c(1 - t), atol=1e-14)
    for r in (c.insert_knot(0.5), c.refine([0.2, 0.4]), c.elevate_degree()):
        np.testing.assert_allclose(r(t), c(t), atol=1e-14)
    with pytest.raises(TypeError, match=r"insert_knot\(\) of a BSplineCurve takes u=, got v="):
        c.insert_knot(v=0.5)
    with pytest.raises(TypeError, match=r"takes the value alone or u=, not both"):
        c.insert_knot(0.5, u=0.5)


def test_one_call_refines_several_directions():
    s = bsolid.BSplineSolid(np.random.default_rng(0).normal(size=(4, 4, 4, 3)), degree=2)
    both = s.refine(u=[0.2, 0.4], w=[0.5])
    assert both.shape == (6, 4, 5)
    assert both == s.refine(u=[0.2, 0.4]).refine(w=[0.5])
    assert s.elevate_degree(u=1, w=2).degree == (3, 2, 4)
    assert s.insert_knot(u=0.3, v=0.25, times=2).shape == (6, 6, 4)
    assert s.restrict(u=(0.2, 0.6), w=(0.5, 1.0)).domain == ((0.2, 0.6), (0.0, 1.0), (0.5, 1.0))
    x = np.random.default_rng(2).uniform(size=(50, 3))
    np.testing.assert_allclose(both.evaluate(x), s.evaluate(x), atol=1e-13)
    mirrored = np.column_stack([1 - x[:, 0], x[:, 1], 1 - x[:, 2]])
    np.testing.assert_allclose(s.reverse(u=True, w=True).evaluate(x), s.evaluate(mirrored), atol=1e-13)
    assert s.reverse(u=False) == s


@pytest.mark.parametrize(
    "call, exc, match",
    [
        # a curve is the subject of its own messages, and has no iso-curves
        (lambda c: c.insert_knot(0.5, times=3), ValueError, r"^times: the curve's knot 0.5 would have multiplicity 4 \(1 \+ 3 inserted\), but interior knots may repeat at most 2 times for degree 2$"),
        (lambda c: c.split(1.0), ValueError, r"^value must lie strictly inside the curve's domain \(0, 1\), got 1$"),
        (lambda c: c.iso(u=0.5), ValueError, r"^iso needs a surface or a solid, got a curve in 2-D$"),
        (lambda c: c.insert_knot(v=0.5), TypeError, r"^insert_knot\(\) of a BSplineCurve takes u=, got v=$"),
        (lambda c: c.swap(0, 1), ValueError, r"^direction must be 0 \(u\) for a curve, got 1$"),
    ],
)
def test_bad_input_on_a_curve(call, exc, match):
    c = bsolid.BSplineCurve(np.random.default_rng(0).normal(size=(4, 2)), degree=2)
    with pytest.raises(exc, match=match):
        call(c)


def test_affine_maps_the_homogeneous_net():
    # a NURBS solid: the points are the map of the points to a few ulps, the
    # weights the same bits; a refined solid's net is not rebuilt from its
    # rounded points, so the identity map changes no value by one bit
    s = bsolid.shapes.torus().refine(u=[0.3])
    a = np.array([[0.8, -0.6, 0.1], [0.6, 0.8, -0.2], [0.05, 0.3, 1.7]])
    b = np.array([1e3, -2.5, 0.125])
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = a, b
    t = s.transform(m)
    assert t.weights.tobytes() == s.weights.tobytes()
    want = s.control_points @ a.T + b
    size = np.abs(s.control_points) @ np.abs(a).T + np.abs(b)
    assert np.all(np.abs(t.control_points - want) <= 4 * np.finfo(float).eps * size)
    x = np.random.default_rng(0).random((50, 3))
    assert s.transform(np.eye(3)).evaluate(x).tobytes() == s.evaluate(x).tobytes()


def test_elevation_by_forty_is_exact():
    c = bsolid.BSplineCurve(np.random.default_rng(2).normal(size=(8, 2)), degree=3, knots=[0, 0, 0, 0, 0.2, 0.5, 0.5, 0.7, 1, 1, 1, 1])
    e = c.elevate_degree(40)
    assert e.degree == 43
    x = np.linspace(0, 1, 201)
    assert np.max(np.abs(e.evaluate(x) - c.evaluate(x))) <= 1e-14 * np.abs(c.control_points).max()


def test_insertion_times_are_bounded_by_the_multiplicity_rule_alone():
    p = bsolid._limits.MAX_DEGREE
    c = bsolid.BSplineCurve(np.random.default_rng(3).normal(size=(p + 2, 2)), degree=p)
    r = c.insert_knot(0.25, times=p)
    assert len(r.knots) == len(c.knots) + p
    with pytest.raises(ValueError, match=rf"^times: the curve's knot 0\.25 would have multiplicity {p + 1} \(0 \+ {p + 1} inserted\), but interior knots may repeat at most {p} times for degree {p}$"):
        c.insert_knot(0.25, times=p + 1)
