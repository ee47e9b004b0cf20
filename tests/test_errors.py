"""Bad input: each rule broken once, the message matched.

Every message names the argument (and direction), the rule and the value.
"""

import numpy as np
import pytest

import bsolid

S = bsolid.BSplineSolid
CP = np.zeros((5, 5, 5, 3))


def _nan_at(shape, flat):
    a = np.ones(shape)
    a.flat[flat] = np.nan
    return a


CASES = [
    # control points
    ("ragged", lambda: S([[[[0, 0, 0], [1, 1]]]]), ValueError, r"control_points must be a rectangular array of numbers \(ragged nesting\)"),
    ("strings", lambda: S([[[["a", "b", "c"]]]]), TypeError, r"control_points must hold real numbers, got an array of dtype <U1"),
    ("None entry", lambda: S(np.array([[[[None, 1, 2]]]], dtype=object)), TypeError, r"control_points must hold real numbers, got NoneType None"),
    ("complex", lambda: S(CP + 1j), TypeError, r"control_points must hold real numbers, got complex values"),
    ("axes for a solid", lambda: S(np.zeros((5, 5, 3))), ValueError, r"control_points must have 4 axes \(n1, n2, n3, dim\) for a solid, got shape \(5, 5, 3\)"),
    ("axes for a curve", lambda: bsolid.BSplineCurve(np.zeros((5, 5, 3))), ValueError, r"control_points must have 2 axes \(n, dim\) for a curve, got shape \(5, 5, 3\)"),
    ("axes for a surface", lambda: bsolid.BSplineSurface(np.zeros(5)), ValueError, r"control_points must have 3 axes \(n1, n2, dim\) for a surface, got shape \(5,\)"),
    ("empty net", lambda: S(np.zeros((0, 5, 5, 3))), ValueError, r"control_points must have at least one point per direction.*got shape \(0, 5, 5, 3\)"),
    ("NaN point", lambda: S(_nan_at(CP.shape, 7)), ValueError, r"control_points must be finite, got NaN at \[0, 0, 2, 1\]"),
    ("inf point", lambda: S(np.full(CP.shape, np.inf)), ValueError, r"control_points must be finite, got inf at \[0, 0, 0, 0\]"),
    # weights
    ("zero weight", lambda: S(CP, weights=np.where(np.arange(125).reshape(5, 5, 5) == 3, 0.0, 1.0)), ValueError, r"weights must be positive, got 0 at \[0, 0, 3\]"),
    ("negative weight", lambda: S(CP, weights=-np.ones((5, 5, 5))), ValueError, r"weights must be positive, got -1 at \[0, 0, 0\]"),
    ("NaN weight", lambda: S(CP, weights=_nan_at((5, 5, 5), 124)), ValueError, r"weights must be positive, got NaN at \[4, 4, 4\]"),
    ("inf weight", lambda: S(CP, weights=np.full((5, 5, 5), np.inf)), ValueError, r"weights must be finite, got inf at \[0, 0, 0\]"),
    ("weights shape", lambda: S(CP, weights=np.ones((5, 5))), ValueError, r"weights must have the control net's shape \(5, 5, 5\), got shape \(5, 5\)"),
    # knots
    ("knot width overflows", lambda: bsolid.BSplineCurve([[0.0], [1.0]], degree=1, knots=[-1e308, -1e308, 1e308, 1e308]), ValueError, r"^the curve's knots must span a finite width, but 1e\+?308 - -1e\+?308 overflows float64$"),
    ("degree above 64", lambda: bsolid.BSplineCurve(np.zeros((70, 1)), degree=65), ValueError, r"^the curve's degree must be at most 64, got 65$"),
    ("solid degree above 64", lambda: S(np.zeros((5, 70, 5, 3)), degree=(2, 65, 2)), ValueError, r"^v-direction degree must be at most 64, got 65$"),
    ("NaN knot", lambda: S(CP, degree=2, knots=[[0, 0, 0, np.nan, 1, 1, 1, 1], None, None]), ValueError, r"u-direction knots must be finite, got NaN at \[3\]"),
    ("decreasing knots", lambda: S(CP, degree=2, knots=[None, [0, 0, 0, 1, 0.5, 1, 1, 1], None]), ValueError, r"v-direction knots must be non-decreasing, got knots\[3\] = 1 > knots\[4\] = 0.5"),
    ("knot count", lambda: S(CP, degree=2, knots=[None, [0, 0, 0, 1, 1, 1, 1], None]), ValueError, r"^v-direction has 5 control points and degree 2, so it needs 8 knots, got 7$"),
    ("curve knot count", lambda: bsolid.BSplineCurve(np.zeros((5, 2)), degree=2, knots=[0, 0, 0, 1, 1, 1, 1]), ValueError, r"^the curve has 5 control points and degree 2, so it needs 8 knots, got 7$"),
    ("curve decreasing knots", lambda: bsolid.BSplineCurve(np.zeros((5, 2)), degree=2, knots=[0, 0, 0, 1, 0.5, 1, 1, 1]), ValueError, r"^the curve's knots must be non-decreasing, got knots\[3\] = 1 > knots\[4\] = 0.5$"),
    ("empty domain", lambda: S(CP, degree=2, knots=[None, None, [0, 0, 0, 0, 0, 0, 1, 1]]), ValueError, r"w-direction knots give an empty domain \[knots\[2\], knots\[5\]\] = \[0, 0\]"),
    ("interior multiplicity", lambda: S(CP, degree=2, knots=[None, None, [0, 0, 0, .5, .5, .5, 1, 1]]), ValueError, r"w-direction knot 0.5 has multiplicity 3, but interior knots may repeat at most 2 times for degree 2"),
    ("end multiplicity", lambda: S(CP, degree=2, knots=[0, 0, 0, 0, .5, 1, 1, 1]), ValueError, r"u-direction knot 0 has multiplicity 4, but end knots may repeat at most 3 times for degree 2"),
    ("not periodic", lambda: bsolid.BSplineCurve(np.zeros((4, 2)), degree=1, closed=True, knots=[0, 1, 2, 3, 4, 5, 7]), ValueError, r"^the curve is closed, so its knots must be periodic: the spacing knots\[2\] - knots\[1\] = 1 must equal knots\[6\] - knots\[5\] = 2$"),
    ("closed knot count", lambda: S(CP, closed=True, knots=[0, 1, 2, 3]), ValueError, r"^u-direction degree cannot be inferred from 4 knots and 5 control points \(a closed direction needs n \+ 2 degree \+ 1 knots\)$"),
    ("knots type", lambda: S(CP, knots="abc"), TypeError, r"knots must be a sequence of numbers or one per direction, got str"),
    ("knots per direction", lambda: S(CP, knots=[[0, 1], [0, 1]]), ValueError, r"knots must be one knot vector or one per direction \(3\), got 2 vectors"),
    # degree
    ("negative degree", lambda: S(CP, degree=-1), ValueError, r"u-direction degree must be a non-negative integer, got -1"),
    ("degree too high", lambda: S(CP, degree=(2, 5, 2)), ValueError, r"^v-direction degree 5 needs at least 6 control points, got 5$"),
    ("curve degree too high", lambda: bsolid.BSplineCurve(np.zeros((3, 2)), degree=3), ValueError, r"^the curve's degree 3 needs at least 4 control points, got 3$"),
    ("degree count", lambda: S(CP, degree=(2, 2)), ValueError, r"degree must be one value or one per direction \(3\), got 2 values"),
    ("float degree", lambda: S(CP, degree=2.5), TypeError, r"degree must be an integer, got float 2.5"),
    ("bool degree", lambda: S(CP, degree=True), TypeError, r"degree must be an integer, got bool"),
    ("closed type", lambda: S(CP, closed="yes"), TypeError, r"closed must be True or False, got str 'yes'"),
    # parameters
    ("outside domain", lambda: S(CP).evaluate([[0.5, 1.5, 0.2]]), ValueError, r"v = 1.5 at params\[0, 1\] is outside the v-direction domain \[0, 1\]"),
    ("below domain", lambda: bsolid.BSplineCurve(np.zeros((3, 2))).evaluate([0.5, -1e-9]), ValueError, r"^u = -1e-9 at params\[1\] is outside the curve's domain \[0, 1\]$"),
    ("NaN parameter", lambda: S(CP).evaluate([[0.5, np.nan, 0.2]]), ValueError, r"v must be finite, got NaN at params\[0, 1\]"),
    ("inf parameter", lambda: S(CP)(0.5, 0.5, np.inf), ValueError, r"w must be finite, got inf at params\[0, 2\]"),
    ("params columns", lambda: S(CP).evaluate([[0.5, 0.2]]), ValueError, r"params must have shape \(\.\.\., 3\) for a BSplineSolid, got shape \(1, 2\)"),
    ("grid outside", lambda: S(CP).evaluate_grid([0, 1], [0, 2], [0]), ValueError, r"v = 2 at v\[1\] is outside the v-direction domain \[0, 1\]"),
    ("grid count", lambda: S(CP).evaluate_grid([0, 1], [0, 1]), TypeError, r"evaluate_grid of a BSplineSolid takes 3 parameter array\(s\), got 2"),
    ("call arity", lambda: S(CP)(0.5, 0.5), TypeError, r"BSplineSolid takes 3 parameter argument\(s\) \(u, v, w\), got 2"),
    ("call broadcast", lambda: S(CP)([0.1, 0.2], [0.1, 0.2, 0.3], 0.5), ValueError, r"parameters u, v, w do not broadcast together"),
    # deriv
    ("negative deriv", lambda: S(CP).derivative([[0.5, 0.5, 0.2]], deriv=(1, -1, 0)), ValueError, r"deriv orders must be non-negative, got \[1, -1, 0\]"),
    ("deriv length", lambda: S(CP).derivative([[0.5, 0.5, 0.2]], deriv=(1, 0)), ValueError, r"deriv must have one order per direction \(3 for a solid\), got \[1, 0\]"),
    ("deriv scalar", lambda: S(CP).derivative([[0.5, 0.5, 0.2]], deriv=1), TypeError, r"deriv must be a sequence of 3 integers for a BSplineSolid, got int 1"),
    ("deriv float", lambda: S(CP).derivative([[0.5, 0.5, 0.2]], deriv=(1.5, 0, 0)), TypeError, r"deriv\[0\] must be an integer, got float 1.5"),
    ("deriv huge", lambda: S(CP).derivative([[0.5, 0.5, 0.2]], deriv=(100, 0, 0)), ValueError, r"deriv orders must be at most 32, got \[100, 0, 0\]"),
    ("curve deriv negative", lambda: bsolid.BSplineCurve(np.zeros((3, 2))).derivative([0.5], -2), ValueError, r"deriv orders must be non-negative, got \[-2\]"),
]


@pytest.mark.parametrize("make, exc, match", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_message(make, exc, match):
    with pytest.raises(exc, match=match):
        make()


def test_knots_module_validate():
    with pytest.raises(ValueError, match=r"^the spline has 3 control points and degree 2, so it needs 6 knots, got 4$"):
        bsolid.knots.validate([0, 0, 1, 1], n=3, degree=2)
    bsolid.knots.validate([0, 0, 0, 1, 1, 1], n=3, degree=2)
    bsolid.knots.validate(bsolid.knots.periodic_uniform(5, 3), n=5, degree=3, closed=True)
    with pytest.raises(ValueError, match=r"^degree must be a non-negative integer, got -1$"):
        bsolid.knots.clamped_uniform(3, -1)
    with pytest.raises(ValueError, match=r"^degree 3 needs at least 4 control points, got 3$"):
        bsolid.knots.periodic_uniform(3, 3)
