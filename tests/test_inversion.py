"""Point inversion near collapsed faces and edges, and for any finite input
(issue 17 item 3, issue 10 item 7; docs/accuracy.md, "Point inversion").

The exact shapes collapse faces: a solid torus's u = 0 onto the tube's centre
circle, a ball's u = 0 onto its centre and v = 0, 1 onto the polar axis, a
solid cylinder's u = 0 onto its axis, a solid helix's u = 0 onto its centre
line. Points placed by closed forms at distances 1e-14 to 1e-3 from each
collapsed set, and near the edges where it meets other faces, must invert to
within rounding of the coordinates, and ``contains`` must say True.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import bsolid
from bsolid import shapes

EPS = np.finfo(float).eps
DELTAS = [10.0**-k for k in range(14, 2, -1)] + [3e-14, 3e-9, 3e-4]
#: the accepted distance, in units of eps times the point's largest coordinate
#: (at least 1); the measured worst case is in docs/accuracy.md
ULPS = 4.0
#: more points per case: BSOLID_ACCURACY_SCALE=50 measures docs/accuracy.md's rows
#: (run with -s to see the worst distance of each case)
SCALE = int(os.environ.get("BSOLID_ACCURACY_SCALE", "1"))


def _check(solid, pts, what):
    pts = np.asarray(pts, dtype=float)
    params, ok, dist = solid.invert(pts)
    scale = np.maximum(np.abs(pts).max(axis=1), 1.0)
    rel = dist / (EPS * scale)
    worst = int(np.argmax(rel))
    assert ok.all(), f"{what}: {np.count_nonzero(~ok)} of {len(pts)} not converged, e.g. {pts[~ok][0]!r}"
    assert rel.max() <= ULPS, f"{what}: distance {dist[worst]:.3g} = {rel[worst]:.3g} ulps at {pts[worst]!r}"
    assert solid.contains(pts).all(), what
    # the parameters found reproduce the distance reported
    np.testing.assert_allclose(np.linalg.norm(solid.evaluate(params) - pts, axis=1), dist, rtol=0, atol=EPS * scale.max())
    if SCALE > 1:
        print(f"{what}: {len(pts)} points, worst {rel.max():.3g} ulps")
    return rel.max()


def _angles(rng, n, lo=0.0, hi=2 * math.pi):
    # the ends themselves (a sector's end faces, the seam of a closed direction) and random ones
    return np.concatenate([[lo, hi, (lo + hi) / 2], rng.uniform(lo, hi, n - 3)])


TORI = [dict(), dict(radius=5.0, tube_radius=0.3), dict(angle=1.5 * math.pi / 2), dict(center=(1.0, -2.0, 0.5))]


@pytest.mark.parametrize("kw", TORI, ids=lambda kw: ",".join(f"{k}={v:.3g}" if isinstance(v, float) else k for k, v in kw.items()) or "default")
@pytest.mark.parametrize("delta", DELTAS)
def test_torus_near_its_centre_circle(kw, delta):
    t = shapes.torus(**kw)
    major = kw.get("radius", 2.0)
    turn = kw.get("angle", 2 * math.pi)
    rng = np.random.default_rng(int(1 / delta) % 2**32)
    a = _angles(rng, 24 * SCALE)  # around the tube
    b = _angles(rng, 24 * SCALE, 0.0, turn)  # around the z axis, the sector's end faces included
    rho = major + delta * np.cos(a)
    pts = np.stack([rho * np.cos(b), rho * np.sin(b), delta * np.sin(a)], axis=-1) + np.asarray(kw.get("center", (0, 0, 0)))
    _check(t, pts, f"torus {kw} at {delta:g} from the centre circle")


@pytest.mark.parametrize("center", [None, (1.0, 2.0, -3.0)])
@pytest.mark.parametrize("radius", [1.0, 3.0])
@pytest.mark.parametrize("delta", DELTAS)
def test_ball_near_its_centre(radius, center, delta):
    s = shapes.sphere(radius, center=center)
    rng = np.random.default_rng(7)
    d = rng.normal(size=(30 * SCALE, 3))
    # along the axis, in the equatorial plane, and random directions
    d = np.concatenate([[[0, 0, 1], [0, 0, -1], [1, 0, 0], [0, 1, 0], [-1, -1, 0]], d])
    d /= np.linalg.norm(d, axis=1)[:, None]
    pts = delta * d + (np.zeros(3) if center is None else np.asarray(center))
    _check(s, pts, f"ball r={radius} at {delta:g} from the centre")


@pytest.mark.parametrize("inner", [0.0, 0.4])
@pytest.mark.parametrize("radius", [1.0, 3.0])
@pytest.mark.parametrize("delta", DELTAS)
def test_sphere_near_its_polar_axis_and_poles(radius, inner, delta):
    s = shapes.sphere(radius, inner_radius=inner)
    rng = np.random.default_rng(9)
    n = 24 * SCALE
    a = _angles(rng, n)
    # inside, near the axis: heights spread over the solid part of the axis
    z = np.concatenate([rng.uniform(inner * radius + 1e-3, radius * (1 - 1e-3), n // 2), -rng.uniform(inner * radius + 1e-3, radius * (1 - 1e-3), n // 2)]) if inner else rng.uniform(-0.999, 0.999, n) * radius
    near_axis = np.stack([delta * np.cos(a), delta * np.sin(a), z], axis=-1)
    # on the outer and inner surfaces, delta from the poles (the edges u = 0, 1 with v = 0, 1)
    th = delta / radius
    pole = []
    for r in [radius] + ([inner] if inner else []):
        for sign in (1.0, -1.0):
            pole.append(np.stack([r * math.sin(th) * np.cos(a), r * math.sin(th) * np.sin(a), np.full_like(a, sign * r * math.cos(th))], axis=-1))
    # just inside the poles, along the axis
    ends = [[0.0, 0.0, sign * (radius - delta)] for sign in (1.0, -1.0)]
    if inner:
        ends += [[0.0, 0.0, sign * (inner + delta)] for sign in (1.0, -1.0)]
    _check(s, np.concatenate([near_axis, *pole, ends]), f"sphere r={radius} inner={inner} at {delta:g} from the polar axis")


@pytest.mark.parametrize("angle", [2 * math.pi, math.pi / 3])
@pytest.mark.parametrize("delta", DELTAS)
def test_solid_cylinder_near_its_axis(angle, delta):
    c = shapes.cylinder(radius=2.0, inner_radius=0.0, height=2.0, angle=angle)
    rng = np.random.default_rng(13)
    a = _angles(rng, 24 * SCALE, 0.0, angle)
    # through the height, and at the end discs (the edges where the axis meets them)
    z = np.concatenate([[0.0, 2.0, delta, 2.0 - delta], rng.uniform(0, 2, 24 * SCALE - 4)])
    pts = np.stack([delta * np.cos(a), delta * np.sin(a), z], axis=-1)
    _check(c, pts, f"cylinder angle={angle:.3g} at {delta:g} from the axis")


@pytest.fixture(scope="module")
def helix():
    return shapes.helix(tolerance=1e-3)


@pytest.mark.parametrize("delta", DELTAS)
def test_solid_helix_near_its_centre_line(helix, delta):
    rng = np.random.default_rng(17)
    v = rng.uniform(0, 1, 24 * SCALE)
    w = np.concatenate([[0.0, 1.0, 0.5], rng.uniform(0, 1, 24 * SCALE - 3)])
    u = np.full(24 * SCALE, delta / 0.5)  # the tube radius is 0.5: u is the distance to the centre line over it
    _check(helix, helix(u, v, w), f"helix at {delta:g} from its centre line")


@given(st.integers(0, 3), st.floats(-14, 0), st.floats(0, 1), st.floats(0, 1), st.integers(0, 2**32 - 1))
def test_random_interior_points_of_the_exact_shapes(kind, log_u, v, w, seed):
    """Random parameters, u log-uniform down to 1e-14 (the collapsed face u = 0
    of each shape), v and w anywhere (the poles of the ball at v = 0, 1)."""
    solid = [shapes.torus(), shapes.sphere(), shapes.cylinder(inner_radius=0.0), shapes.torus(radius=3, tube_radius=2.5, inner_tube_radius=0.5)][kind]
    rng = np.random.default_rng(seed)
    uvw = np.array([[10.0**log_u, v, w], [rng.uniform(), v, w], [rng.uniform(), 10.0 ** rng.uniform(-14, 0), w], [rng.uniform(), 1 - 10.0 ** rng.uniform(-14, -1), w]])
    _check(solid, solid.evaluate(uvw), f"shape {kind} at {uvw.tolist()}")


BULK = {
    "torus": lambda: shapes.torus(),
    "ball": lambda: shapes.sphere(),
    "solid cylinder": lambda: shapes.cylinder(inner_radius=0.0),
    "hollow torus": lambda: shapes.torus(radius=3, tube_radius=2.5, inner_tube_radius=0.5),
    "torus sector, moved": lambda: shapes.torus(angle=2.0, center=(1.0, -2.0, 0.5)),
    "shell": lambda: shapes.sphere(3.0, inner_radius=0.4),
    "ball, moved": lambda: shapes.sphere(center=(1, 2, -3)),
    "helix": lambda: shapes.helix(tolerance=1e-3),
}


@pytest.mark.parametrize("make", BULK.values(), ids=BULK.keys())
def test_random_parameters_in_bulk(make):
    """2000 random parameters per shape: for half, u log-uniform from 1e-14
    to 1; for 30 %, v within 1e-14 to 0.1 of an end."""
    s = make()
    rng = np.random.default_rng(2)
    n = 2000 * SCALE
    u = np.where(rng.uniform(size=n) < 0.5, 10.0 ** rng.uniform(-14, 0, n), rng.uniform(0, 1, n))
    v = np.where(rng.uniform(size=n) < 0.3, 10.0 ** rng.uniform(-14, -1, n), rng.uniform(0, 1, n))
    v = np.where(rng.uniform(size=n) < 0.5, v, 1 - v)
    _check(s, s.evaluate(np.column_stack([u, v, rng.uniform(0, 1, n)])), "random parameters")


# ----- any finite input: finite results ----------------------------------------


@pytest.mark.parametrize(
    "point",
    [[1e200, 0, 0], [1e300, 1e300, 1e300], [1.7e308, -1.7e308, 1e308], [-1.7976931348623157e308] * 3, [1e-320, 0, 0], [0, 0, 0]],
)
def test_invert_reports_finite_distances_for_any_finite_point(point):
    for s in [shapes.torus(), shapes.box(), shapes.box(size=(1e300, 1e300, 1e300)), shapes.box(size=(1e-300, 1e-300, 1e-300))]:
        params, ok, dist = s.invert([point])
        assert np.isfinite(params).all() and np.isfinite(dist).all(), (s, point, params, dist)
        lo, hi = np.array(s.domain).T
        assert ((lo <= params) & (params <= hi)).all()
        # the distance reported is that of the parameters returned (saturated at the largest float)
        scale = 2.0**600 if np.abs(point).max() > 1e150 else 1.0
        with np.errstate(over="ignore"):
            true = float(np.linalg.norm(s.evaluate(params[0]) / scale - np.asarray(point) / scale)) * scale
        assert dist[0] == pytest.approx(min(true, np.finfo(float).max), rel=1e-12, abs=1e-300)


def test_points_outside_reach_the_closest_boundary_point():
    t = shapes.torus(radius=2, tube_radius=1)
    # the point on the axis below: the torus's v was turned round (right-handed,
    # issue 15), and this is the point whose iteration runs as the one above
    # did before; the one above now stops short (the test below)
    params, ok, dist = t.invert([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [0.0, 0.0, -5.0]])
    assert not ok.any()
    # closest points: the inner equator (1 away), the outer equator (1 away), the bottom circle
    np.testing.assert_allclose(dist, [1.0, 1.0, math.hypot(2.0, 5.0) - 1.0], rtol=0, atol=1e-14)


@pytest.mark.xfail(strict=True, reason="known, before issue 15 too (for the point below): on the axis, "
                   "far outside, every point of a circle is closest; Gauss-Newton stops at v = 0.714 instead of 0.75")
def test_a_far_point_on_the_axis_reaches_the_closest_circle():
    t = shapes.torus(radius=2, tube_radius=1)
    _, _, dist = t.invert([[0.0, 0.0, 5.0]])
    np.testing.assert_allclose(dist, [math.hypot(2.0, 5.0) - 1.0], rtol=0, atol=1e-14)
