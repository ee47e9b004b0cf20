"""Exact shapes, building operations and analysis: radii to a few ulps,
volumes against closed forms to 1e-12, inversion, validity, the helix's
deviation against an independent measurement."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import bsolid
from bsolid import shapes

ULP = np.finfo(float).eps


def _grid(s, n=9):
    return s.evaluate_grid(*[np.linspace(lo, hi, n) for lo, hi in s.domain])


# ----- exact radii --------------------------------------------------------


@pytest.mark.parametrize("angle", [2 * math.pi, math.pi / 3, 1.5 * math.pi])
def test_cylinder_walls_sit_at_their_radii(angle):
    c = shapes.cylinder(radius=2.0, inner_radius=0.5, height=3.0, angle=angle)
    g = _grid(c, 33)
    r = np.hypot(g[..., 0], g[..., 1])
    np.testing.assert_allclose(r[-1], 2.0, rtol=0, atol=4 * 2 * ULP)
    np.testing.assert_allclose(r[0], 0.5, rtol=0, atol=4 * 0.5 * ULP)
    np.testing.assert_allclose(g[:, :, 0, 2], 0.0, atol=0)
    np.testing.assert_allclose(g[:, :, -1, 2], 3.0, atol=4 * 3 * ULP)
    # the arc spans exactly the requested angle
    end = c(1.0, 1.0, 0.0)
    np.testing.assert_allclose(math.atan2(end[1], end[0]) % (2 * math.pi), angle % (2 * math.pi), atol=1e-15)


def test_torus_surface_sits_at_the_tube_radius():
    t = shapes.torus(radius=3.0, tube_radius=1.25, inner_tube_radius=0.5)
    g = _grid(t, 41)
    rho = np.hypot(np.hypot(g[..., 0], g[..., 1]) - 3.0, g[..., 2])
    np.testing.assert_allclose(rho[-1], 1.25, rtol=0, atol=8 * 3 * ULP)
    np.testing.assert_allclose(rho[0], 0.5, rtol=0, atol=8 * 3 * ULP)


def test_sphere_surface_sits_at_the_radius():
    s = shapes.sphere(radius=1.5, inner_radius=0.25)
    g = _grid(s, 41)
    np.testing.assert_allclose(np.linalg.norm(g[-1], axis=-1), 1.5, rtol=0, atol=4 * 1.5 * ULP)
    np.testing.assert_allclose(np.linalg.norm(g[0], axis=-1), 0.25, rtol=0, atol=4 * 0.25 * ULP)
    # poles: v runs from the north pole to the south pole (right-handed)
    np.testing.assert_allclose(s(1.0, 0.0, 0.3), [0, 0, 1.5], rtol=0, atol=2 * 1.5 * ULP)
    np.testing.assert_allclose(s(1.0, 1.0, 0.3), [0, 0, -1.5], rtol=0, atol=2 * 1.5 * ULP)


# ----- volumes, centroids, integrals against closed forms ------------------


@pytest.mark.parametrize(
    "make, volume",
    [
        (lambda: shapes.box((1.0, 2.0, 3.0), origin=(-1, 5, 2)), 6.0),
        (lambda: shapes.cylinder(radius=2, inner_radius=1, height=2), math.pi * (4 - 1) * 2),
        (lambda: shapes.cylinder(radius=1.5, inner_radius=0, height=0.7), math.pi * 1.5**2 * 0.7),
        (lambda: shapes.cylinder(radius=2, inner_radius=1, height=1, angle=math.pi / 3), math.pi / 3 / 2 * (4 - 1)),
        (lambda: shapes.torus(radius=2, tube_radius=1), 2 * math.pi**2 * 2 * 1),
        (lambda: shapes.torus(radius=3, tube_radius=1, inner_tube_radius=0.5), 2 * math.pi**2 * 3 * (1 - 0.25)),
        (lambda: shapes.torus(radius=3, tube_radius=1, angle=math.pi / 2), 2 * math.pi**2 * 3 / 4),
        (lambda: shapes.sphere(radius=1.3), 4 / 3 * math.pi * 1.3**3),
        (lambda: shapes.sphere(radius=2, inner_radius=1), 4 / 3 * math.pi * (8 - 1)),
    ],
    ids=["box", "hollow-cylinder", "solid-cylinder", "sector", "torus", "hollow-torus", "quarter-torus", "ball", "shell"],
)
def test_volume_against_closed_forms(make, volume):
    s = make()
    assert abs(s.volume() - volume) <= 1e-12 * volume


def test_centroids():
    np.testing.assert_allclose(shapes.box((1, 2, 3), origin=(1, 1, 1)).centroid(), [1.5, 2, 2.5], atol=1e-14)
    np.testing.assert_allclose(shapes.cylinder(height=3).centroid(), [0, 0, 1.5], atol=1e-13)
    # a half ball (sector of angle pi of a solid cylinder... ) : half disk centroid 4 r / (3 pi)
    half = shapes.cylinder(radius=1, inner_radius=0, height=1, angle=math.pi)
    np.testing.assert_allclose(half.centroid(), [0, 4 / (3 * math.pi), 0.5], atol=1e-13)


def test_integrate_polar_moment_of_a_cylinder():
    c = shapes.cylinder(radius=2, inner_radius=0, height=1.5)
    got = c.integrate(lambda p: p[:, 0] ** 2 + p[:, 1] ** 2)
    want = math.pi * 2**4 * 1.5 / 2
    assert abs(got - want) <= 1e-12 * want
    vec = c.integrate(lambda p: np.stack([np.ones(len(p)), p[:, 2]], axis=1))
    np.testing.assert_allclose(vec, [c.volume(), c.volume() * 0.75], rtol=1e-12)


def test_polynomial_volume_is_exact_for_a_random_solid():
    """A trilinear-plus-noise solid: its volume from bsolid equals scipy-free
    brute force (many more Gauss points), since 2p+1 points are exact."""
    rng = np.random.default_rng(3)
    g = np.linspace(0, 1, 4)
    pts = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1) + rng.uniform(-0.05, 0.05, (4, 4, 4, 3))
    s = bsolid.BSplineSolid(pts, degree=2)
    _, _, w_fine = s.quadrature(12)
    assert abs(s.volume() - w_fine.sum()) <= 1e-13


# ----- inversion and containment ------------------------------------------


@pytest.mark.parametrize("make", [shapes.torus, shapes.cylinder, lambda: shapes.sphere(inner_radius=0.5), shapes.box])
def test_invert_returns_the_parameters(make):
    s = make()
    rng = np.random.default_rng(5)
    uvw = np.stack([rng.uniform(0.02, 0.98, 300) for _ in range(3)], axis=1)
    params, ok, dist = s.invert(s.evaluate(uvw))
    assert ok.all() and dist.max() <= 1e-12
    np.testing.assert_allclose(params, uvw, rtol=0, atol=1e-9)


@given(st.integers(0, 2**32 - 1))
def test_invert_random_perturbed_boxes(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 5))
    g = np.linspace(0, 1, n)
    pts = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1) + rng.uniform(-0.1, 0.1, (n, n, n, 3)) / n
    s = bsolid.BSplineSolid(pts, degree=min(2, n - 1), weights=rng.uniform(0.8, 1.25, (n, n, n)))
    assert s.is_valid()
    uvw = rng.uniform(0, 1, (50, 3))
    params, ok, _ = s.invert(s.evaluate(uvw))
    assert ok.all()
    np.testing.assert_allclose(params, uvw, rtol=0, atol=1e-8)


def test_contains_and_points_outside():
    t = shapes.torus(radius=2, tube_radius=1)
    inside = t.contains([[2, 0, 0], [0, -2.9, 0], [2.5, 0, 0.5]])
    outside = t.contains([[0, 0, 0], [3.1, 0, 0], [2, 0, 1.01]])
    assert inside.all() and not outside.any()
    params, ok, dist = t.invert([[0.0, 0.0, 0.0]])
    # the hole's centre is 1 from the inner equator: not converged, and the
    # closest point reached is at least that far (and not much farther)
    assert not ok[0] and 1.0 - 1e-12 <= dist[0] < 1.05
    assert abs(np.linalg.norm(t.evaluate(params[0])) - dist[0]) < 1e-12


# ----- validity ------------------------------------------------------------


def test_validity_reports():
    assert shapes.box().is_valid()
    rep = shapes.cylinder(inner_radius=0).validity_report()
    assert rep.valid and rep.degenerate and not rep.folded  # the axis is a collapsed face
    g = np.linspace(0, 1, 3)
    pts = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1)
    pts[1, :, :, 0] = 1.5  # the middle u-layer beyond the last one: x(u) turns back, the map folds
    folded = bsolid.BSplineSolid(pts, degree=2).validity_report()
    assert not folded.valid and folded.folded
    assert "NOT valid" in str(folded) and "folded cell" in str(folded)
    np.testing.assert_array_less(folded.folded[0].min_det, 0)
    assert bsolid.BSplineSolid(pts, degree=2).is_valid() is False


RIGHT_HANDED = {
    "box": lambda: shapes.box(),
    "cylinder": lambda: shapes.cylinder(),
    "hollow cylinder": lambda: shapes.cylinder(2.0, inner_radius=1.0),
    "cylinder sector": lambda: shapes.cylinder(angle=2.0),
    "ball": lambda: shapes.sphere(),
    "shell": lambda: shapes.sphere(1.0, inner_radius=0.5),
    "torus": lambda: shapes.torus(),
    "hollow torus": lambda: shapes.torus(2.0, 1.0, inner_tube_radius=0.5),
    "torus sector": lambda: shapes.torus(angle=3.0),
    "helix": lambda: shapes.helix(tolerance=1e-3),
    "hollow helix": lambda: shapes.helix(tube_radius=0.5, inner_tube_radius=0.2, tolerance=1e-3),
}


@pytest.mark.parametrize("name", RIGHT_HANDED)
def test_every_shape_is_right_handed(name):
    """det J > 0 inside every cell (IGA codes expect it); torus, sphere and
    helix were left-handed before their v was turned round."""
    s = RIGHT_HANDED[name]()
    rep = s.validity_report()
    assert rep.status == "valid" and rep.right_handed and rep.orientation == 1 and rep.min_det > 0
    assert str(rep).startswith("valid:")


def test_turned_shapes_keep_their_geometry():
    """Turning v round moved no point off its shape: the torus's points lie in
    its tube, the ball's in the ball, and v = 0 is still the outer equator
    (torus) or now the north pole (ball)."""
    rng = np.random.default_rng(3)
    x = shapes.torus().evaluate(rng.random((500, 3)))
    assert ((np.hypot(x[:, 0], x[:, 1]) - 2) ** 2 + x[:, 2] ** 2 <= 1 + 1e-12).all()
    np.testing.assert_allclose(shapes.torus()(1.0, 0.0, 0.0), [3.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(shapes.torus()(1.0, 0.25, 0.0), [2.0, 0.0, -1.0], atol=1e-15)
    np.testing.assert_allclose(shapes.sphere()(1.0, 0.0, 0.3)[2], 1.0, atol=1e-15)
    assert (np.linalg.norm(shapes.sphere().evaluate(rng.random((500, 3))), axis=-1) <= 1 + 1e-12).all()
    np.testing.assert_allclose(shapes.torus().volume(), 2 * np.pi**2 * 2, rtol=1e-13)


def test_left_handed_is_reported_apart_from_valid_and_folded():
    rep = shapes.box().reverse(u=True).validity_report()
    assert rep.valid and rep.status == "left-handed" and not rep.right_handed and rep.orientation == -1
    assert str(rep).startswith("valid but left-handed (det J < 0; reverse(u=True) makes it right-handed):")
    g = np.linspace(0, 1, 3)
    pts = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1)
    pts[1, :, :, 0] = 1.5
    folded = bsolid.BSplineSolid(pts, degree=2).validity_report()
    assert folded.status == "folded" and str(folded).startswith("NOT valid (folded):")


def test_jacobian_determinant_of_the_box():
    b = shapes.box((1, 2, 3))
    np.testing.assert_allclose(b.jacobian_determinant(np.full((4, 3), 0.5)), 6.0)


# ----- building operations --------------------------------------------------


def test_extrude_revolve_ruled():
    disk = shapes.cylinder(radius=1, inner_radius=0.5, height=1).iso(w=0.0)  # an annulus at z = 0
    ext = shapes.extrude(disk, (0, 0, 2))
    assert abs(ext.volume() - math.pi * 0.75 * 2) <= 1e-12 * ext.volume()
    np.testing.assert_allclose(ext(0.3, 0.6, 1.0) - ext(0.3, 0.6, 0.0), [0, 0, 2], atol=1e-15)
    # revolve a unit square in the xz-plane about z: a hollow cylinder r in [1, 2], height 1
    sq = bsolid.BSplineSurface([[[1, 0, 0], [1, 0, 1]], [[2, 0, 0], [2, 0, 1]]])
    rev = shapes.revolve(sq)
    assert rev.closed == (False, False, True)
    assert abs(rev.volume() - math.pi * 3) <= 1e-12 * 3 * math.pi
    g = _grid(rev, 17)
    np.testing.assert_allclose(np.hypot(g[-1, ..., 0], g[-1, ..., 1]), 2.0, atol=8 * ULP)
    a = bsolid.BSplineSurface(np.random.default_rng(0).normal(size=(3, 4, 3)))
    b = a.translate((0, 0, 3))
    r = shapes.ruled(a, b)
    np.testing.assert_allclose(r.iso(w=0.0).evaluate([[0.2, 0.7]]), a.evaluate([[0.2, 0.7]]), atol=1e-15)
    np.testing.assert_allclose(r.iso(w=1.0).evaluate([[0.2, 0.7]]), b.evaluate([[0.2, 0.7]]), atol=1e-15)


def test_loft_reproduces_every_section():
    base = shapes.cylinder(radius=1, inner_radius=0.3, height=1).iso(w=0.0)
    secs = [base.scale((1 + 0.3 * k, 1 + 0.3 * k, 1)).translate((0.2 * k, 0, k)) for k in range(5)]
    lo = shapes.loft(secs, degree=3, params=[0, 0.2, 0.5, 0.7, 1.0])
    assert lo.degree == (1, 2, 3)
    for k, t in enumerate([0, 0.2, 0.5, 0.7, 1.0]):
        uv = np.random.default_rng(k).uniform(0, 1, (20, 2))
        np.testing.assert_allclose(lo.iso(w=t).evaluate(uv), secs[k].evaluate(uv), atol=1e-13)
    auto = shapes.loft(secs)
    assert auto.domain[2] == (0.0, 1.0)


def test_sweep_along_a_straight_line_is_an_extrusion():
    disk = shapes.cylinder(radius=1, inner_radius=0, height=1).iso(w=0.0)
    path = bsolid.BSplineCurve([[0, 0, 0], [0, 0, 1], [0, 0, 2]], degree=1)
    sw = shapes.sweep(disk, path, sections=5)
    assert abs(sw.volume() - math.pi * 2) <= 1e-12 * 2 * math.pi
    circ = sw(1.0, np.linspace(0, 1, 9), 0.37)
    np.testing.assert_allclose(np.hypot(circ[:, 0], circ[:, 1]), 1.0, atol=1e-14)


def _true_helix_distance(points, params, R, r, pitch, turns):
    """Independent measurement: distance from each NURBS point to the true
    helical solid's point with the same radial fraction, found in the
    meridian plane through the NURBS point (no use of bsolid)."""
    x, y, z = points.T
    u, _, w = params.T
    theta_nominal = 2 * math.pi * turns * w
    phi = np.arctan2(y, x)
    # unwrap the polar angle to the turn the parameter w is on
    theta = phi + 2 * math.pi * np.round((theta_nominal - phi) / (2 * math.pi))
    zc = pitch / (2 * math.pi) * theta
    rho_q = np.hypot(x, y)
    d_plane = np.hypot(rho_q - R, z - zc)  # distance from the tube centre in that plane
    return np.abs(d_plane - u * r)


@pytest.mark.parametrize("tol", [1e-2, 1e-4])
def test_helix_deviation_matches_an_independent_measurement(tol):
    R, r, pitch, turns = 2.0, 0.5, 2.0, 2.0
    solid, dev = shapes.helix_fit(radius=R, tube_radius=r, pitch=pitch, turns=turns, tolerance=tol)
    assert 0 < dev <= tol
    rng = np.random.default_rng(1)
    params = rng.uniform(0, 1, (20000, 3))
    params[:, 0] = rng.choice([0.0, 0.5, 1.0], 20000)
    measured = _true_helix_distance(solid.evaluate(params), params, R, r, pitch, turns)
    # the meridian-plane distance never exceeds the 3-D distance reported, and is of its size
    assert measured.max() <= dev * (1 + 1e-6) + 1e-12
    assert measured.max() >= 0.05 * dev
    # the sections are exact: at w = k / K the solid lies on the true helix to rounding
    K = solid.shape[2] - 1
    exact = params.copy()
    exact[:, 2] = rng.integers(0, K + 1, 20000) / K
    assert _true_helix_distance(solid.evaluate(exact), exact, R, r, pitch, turns).max() <= 1e-12


# ----- bad input -------------------------------------------------------------


@pytest.mark.parametrize(
    "call, exc, match",
    [
        (lambda: shapes.cylinder(radius=1, inner_radius=1), ValueError, r"inner_radius must satisfy 0 <= inner_radius < radius = 1, got 1"),
        (lambda: shapes.cylinder(radius=-1), ValueError, r"radius must be positive and finite, got -1"),
        (lambda: shapes.cylinder(height=0), ValueError, r"height must be positive and finite, got 0"),
        (lambda: shapes.cylinder(angle=7.0), ValueError, r"angle must be in \(0, 2 pi\], got 7"),
        (lambda: shapes.torus(radius=1, tube_radius=2), ValueError, r"tube_radius must be smaller than radius = 1, got 2"),
        (lambda: shapes.sphere(radius=np.nan), ValueError, r"radius must be positive and finite, got NaN"),
        (lambda: shapes.box((1, 0, 1)), ValueError, r"size\[1\] must be positive and finite, got 0"),
        (lambda: shapes.extrude(shapes.box().iso(u=0), (0, 0, 0)), ValueError, r"^vector must be a non-zero vector, got \(0, 0, 0\)$"),
        (lambda: shapes.extrude(shapes.box(), (0, 0, 1)), TypeError, r"surface must be a BSplineCurve or BSplineSurface, got BSplineSolid"),
        (lambda: shapes.revolve(shapes.box().iso(u=0), axis_direction=(0, 0, 0)), ValueError, r"^axis_direction must be a non-zero vector, got \(0, 0, 0\)$"),
        (lambda: shapes.ruled(shapes.box().iso(u=0), shapes.cylinder().iso(u=0)), ValueError, r"^surfaces: item 1 does not match item 0 \(its u-direction degree is 2, item 0's is 1\); make them compatible with elevate_degree and refine first$"),
        (lambda: shapes.loft([shapes.box().iso(u=0)]), ValueError, r"^surfaces must hold at least 2 sections, got 1$"),
        (lambda: shapes.loft([shapes.box().iso(u=0)] * 2), ValueError, r"^surfaces: sections 0 and 1 coincide$"),
        (lambda: shapes.loft([shapes.box().iso(u=0), shapes.box().iso(u=1)], params=[0, 0]), ValueError, r"^params must be strictly increasing, got params\[0\] = 0 >= params\[1\] = 0$"),
        (lambda: shapes.helix(tube_radius=3), ValueError, r"tube_radius must be smaller than radius = 2, got 3"),
        (lambda: shapes.helix(tolerance=0), ValueError, r"tolerance must be positive and finite, got 0"),
        (lambda: shapes.box().invert([[0, 0]]), ValueError, r"points must have shape \(\.\.\., 3\), got shape \(1, 2\)"),
        (lambda: shapes.box().invert([[0, np.nan, 0]]), ValueError, r"points must be finite, got NaN at \[0, 1\]"),
        (lambda: bsolid.BSplineSolid(np.zeros((2, 2, 2, 2))).volume(), ValueError, r"^volume needs a solid in 3-D, got a solid in 2-D$"),
        (lambda: shapes.sweep(shapes.box().iso(u=0), bsolid.BSplineCurve(np.eye(4)[:3])), ValueError, r"^path must be a curve in 2-D or 3-D, got a curve in 4-D$"),
    ],
)
def test_bad_input(call, exc, match):
    with pytest.raises(exc, match=match):
        call()


def test_info_says_left_handed(tmp_path, capsys):
    from bsolid import cli

    bsolid.save(tmp_path / "lh.json", shapes.box().reverse(u=True))
    bsolid.save(tmp_path / "t.json", shapes.torus())
    assert cli.main(["info", str(tmp_path / "lh.json"), str(tmp_path / "t.json")]) == 0
    out = capsys.readouterr().out
    assert "    valid but left-handed (det J < 0; reverse(u=True) makes it right-handed): 1 cells" in out
    assert "    valid: 16 cells, det J in [4.634, 110.6]" in out
