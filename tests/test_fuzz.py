"""Arbitrary input reaches the API: it either works or raises ValueError /
TypeError. Never a panic (PanicException is not an Exception subclass), never
a hang, never NaN from input that was accepted."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import bsolid

CLASSES = [bsolid.BSplineCurve, bsolid.BSplineSurface, bsolid.BSplineSolid]

floats = st.floats(allow_nan=True, allow_infinity=True, width=64) | st.sampled_from([0.0, 1.0, -1.0, 0.5, 1e308, -1e-308])
small_arrays = hnp.arrays(np.float64, hnp.array_shapes(min_dims=0, max_dims=5, min_side=0, max_side=4), elements=floats)
degrees = st.none() | st.integers(-3, 6) | st.lists(st.none() | st.integers(-2, 5), min_size=0, max_size=4)
knot_lists = st.none() | st.lists(floats, max_size=10) | st.lists(st.none() | st.lists(floats, max_size=10), max_size=4)
closed = st.booleans() | st.lists(st.booleans(), max_size=4)


def _expect_ok_or_clean_error(fn):
    try:
        return fn(), None
    except (ValueError, TypeError) as exc:
        assert str(exc), "an error must say what is wrong"
        return None, exc


@given(st.sampled_from(CLASSES), small_arrays, st.none() | small_arrays, degrees, knot_lists, closed, small_arrays,
       st.lists(st.integers(-2, 40), max_size=4))
def test_arbitrary_input_never_panics(cls, cp, weights, degree, knots, closed_, params, deriv):
    s, _ = _expect_ok_or_clean_error(lambda: cls(cp, degree=degree, knots=knots, weights=weights, closed=closed_))
    if s is None:
        return
    for call in (
        lambda: s.evaluate(params),
        lambda: s.jacobian(params),
        lambda: s.derivative(params, deriv if cls is not bsolid.BSplineCurve else (deriv[0] if deriv else 1)),
        lambda: s.evaluate_grid(*([params.ravel()] * s._NDIR)),
    ):
        out, err = _expect_ok_or_clean_error(call)
        if out is not None:
            assert np.isfinite(out).all(), "accepted input must give finite output"


@given(st.sampled_from(CLASSES), st.data())
def test_valid_splines_at_arbitrary_parameters(cls, data):
    """A valid spline and arbitrary parameter arrays: a result for in-domain rows, else a ValueError."""
    nd = cls._NDIR
    n = data.draw(st.integers(1, 5))
    cp = np.random.default_rng(n).normal(size=(n,) * nd + (2,))
    s = cls(cp, weights=np.full((n,) * nd, 0.5))
    params = data.draw(hnp.arrays(np.float64, st.tuples(st.integers(0, 5), st.just(nd)), elements=floats))
    out, err = _expect_ok_or_clean_error(lambda: s.evaluate(params if nd > 1 else params[:, 0]))
    inside = np.all((params >= 0) & (params <= 1))
    assert (out is not None) == bool(inside)
    if out is not None:
        assert np.isfinite(out).all()


@given(st.integers(-2, 6), st.lists(floats, max_size=12), st.integers(-2, 12), hnp.arrays(np.float64, st.integers(0, 5), elements=floats),
       st.integers(-2, 40))
def test_basis_never_panics(degree, knots, index, t, deriv):
    out, _ = _expect_ok_or_clean_error(lambda: bsolid.basis(degree, knots, index, t, deriv=deriv))
    if out is not None:
        assert np.isfinite(out).all()


def test_extreme_weights_are_rescaled_exactly():
    """Weights are scaled by one power of two inside, so huge or tiny uniform weights
    give the points of unit weights (bit for bit when they are powers of two)."""
    cp = np.random.default_rng(0).normal(size=(5, 2)) * 1e10
    ref = bsolid.BSplineCurve(cp, weights=np.ones(5)).evaluate(np.linspace(0, 1, 11))
    for w in (2.0**900, 2.0**-1000):
        np.testing.assert_array_equal(bsolid.BSplineCurve(cp, weights=np.full(5, w)).evaluate(np.linspace(0, 1, 11)), ref)
    for w in (1e300, 1e-300):
        got = bsolid.BSplineCurve(cp, weights=np.full(5, w)).evaluate(np.linspace(0, 1, 11))
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-15 * np.abs(cp).max())
    wide = bsolid.BSplineCurve(cp, weights=[1e-150, 1.0, 1e150, 1.0, 1e-150]).evaluate(np.linspace(0, 1, 101))
    assert np.isfinite(wide).all()


def test_unrepresentable_input_is_an_error_not_nan():
    cp = np.array([[1e300, -1e300], [0.0, 1e-300], [1e300, 1e300]])
    with pytest.raises(ValueError, match=r"weights and control points do not fit in float64 together.* at \[2\]"):
        bsolid.BSplineCurve(cp, weights=[1e-200, 1.0, 1e200])
    # knots 1e-300 apart: the derivative is about 1e300 / 1e-300 and overflows
    c = bsolid.BSplineCurve([[0.0], [1e300]], degree=1, knots=[0, 0, 1e-300, 1e-300])
    assert np.isfinite(c.evaluate([0.0, 1e-300])).all()
    with pytest.raises(ValueError, match=r"derivative overflows float64 at params\[0\]"):
        c.derivative([0.0])
    with pytest.raises(ValueError, match=r"evaluate_grid overflows float64 at u\[0\]"):
        c.evaluate_grid([0.0], deriv=1)


@given(st.sampled_from(CLASSES), st.integers(1, 5), st.integers(0, 3), st.booleans(), st.data())
def test_operations_on_arbitrary_arguments_never_panic(cls, n, degree, closed_, data):
    """Refinement, extraction and analysis with arbitrary directions, values and
    counts: a result or a clean ValueError/TypeError, and never NaN."""
    nd = cls._NDIR
    degree = min(degree, n - 1)
    if closed_ and degree == 0:
        closed_ = False
    cp = np.random.default_rng(n).normal(size=(n,) * nd + (3,))
    s = cls(cp, degree=degree, weights=np.full((n,) * nd, 2.0), closed=closed_)
    direction = data.draw(st.sampled_from(["u", "v", "w", "x", None]))
    value = data.draw(floats)
    times = data.draw(st.integers(-2, 5))
    kw = lambda x: {} if direction is None else {direction: x}
    calls = [
        lambda: s.insert_knot(**kw(value), times=times),
        lambda: s.insert_knot(value, times),
        lambda: s.refine(**kw([value, value])),
        lambda: s.refine([value, value]),
        lambda: s.elevate_degree(**kw(times)),
        lambda: s.elevate_degree(times),
        lambda: s.split(**kw(value)),
        lambda: s.split(value),
        lambda: s.reverse(**kw(True)),
        lambda: s.iso(**kw(value)),
        lambda: s.restrict(**kw((value, value + 0.5))),
        lambda: s.clamped(),
        lambda: s.translate([value] * 3),
        lambda: s.rotate(value),
    ]
    if nd == 3:
        calls += [lambda: s.volume(), lambda: s.invert([[value, 0.0, 0.0]]), lambda: s.validity_report()]
    for call in calls:
        out, _ = _expect_ok_or_clean_error(call)
        if isinstance(out, (bsolid.BSplineCurve, bsolid.BSplineSurface, bsolid.BSplineSolid)):
            assert np.isfinite(out.control_points).all()
            dom = [out.domain] if out._NDIR == 1 else out.domain
            assert np.isfinite(out.evaluate(np.array([[lo for lo, _ in dom]]) if out._NDIR > 1 else [dom[0][0]])).all()
