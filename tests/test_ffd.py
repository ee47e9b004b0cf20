"""Free-form deformation (bsolid.ffd, issue 14): the embedding is exact, the
deformation agrees with splinepy's FFD and with Sederberg and Parry's
Bernstein formula to 1e-12, normals and volumes follow the Jacobian, meshes
keep their topology through every format, and bad input is a clear error."""

import math
import os
import warnings
from math import comb

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import bsolid
from bsolid import ffd, plot, shapes
from bsolid.ffd import FFD, FoldWarning


def cloud(n=500, seed=0, lo=(-1.0, -2.0, 0.5), hi=(3.0, 1.0, 2.0)):
    return np.random.default_rng(seed).uniform(lo, hi, (n, 3))


def size_of(p):
    return float(np.max(np.abs(p)))


# ----- requirement 1: the embedding --------------------------------------------------------------


def test_box_lattice_is_affine_and_maps_points_to_themselves():
    P = cloud()
    f = FFD.around(P, shape=(6, 5, 4), degree=(3, 2, 3), padding=0.05)
    lo, hi = f.box
    np.testing.assert_array_equal(f.params, (P - lo) / (hi - lo))
    # r(params) == points to 1e-12 of their size, and the undeformed FFD does the same
    assert np.abs(f.lattice.evaluate(f.params) - P).max() <= 1e-12 * size_of(P)
    assert np.abs(f.deform() - P).max() <= 1e-12 * size_of(P)
    # the lattice really is the affine map: its Jacobian is diag(hi - lo) everywhere
    J = f.lattice.jacobian(np.random.default_rng(1).uniform(0, 1, (50, 3)))
    np.testing.assert_allclose(J, np.broadcast_to(np.diag(hi - lo), J.shape), rtol=0, atol=1e-12 * size_of(hi - lo))
    assert f.inside.all() and not f.params.flags.writeable and not f.points.flags.writeable


@settings(max_examples=40)
@given(n=st.integers(2, 40), seed=st.integers(0, 10_000), shape=st.tuples(*[st.integers(2, 7)] * 3),
       degree=st.integers(1, 4), padding=st.floats(0.001, 0.5), scale=st.floats(1e-3, 1e3), shift=st.floats(-1e3, 1e3))
def test_identity_lattice_maps_points_to_themselves(n, seed, shape, degree, padding, scale, shift):
    P = np.random.default_rng(seed).normal(size=(n, 3)) * scale + shift
    shape = tuple(max(s, degree + 1) for s in shape)
    f = FFD.around(P, shape=shape, degree=degree, padding=padding)
    size = max(size_of(P), scale)
    assert np.abs(f.deform() - P).max() <= 1e-12 * size
    assert np.all((f.params >= 0) & (f.params <= 1))
    # J from differences of control points of size |P|, over a box of side hi - lo: rounding of eps |P| / (hi - lo)
    lo, hi = f.box
    np.testing.assert_allclose(f.jacobian_determinant(), 1.0, rtol=0, atol=64 * np.finfo(float).eps * size / float((hi - lo).min()))


def test_general_lattice_embeds_by_inversion_and_keeps_points_outside():
    torus = shapes.torus(2.0, 1.0)
    rng = np.random.default_rng(3)
    inside = torus.evaluate(rng.uniform(0, 1, (300, 3)))
    outside = np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0], [0.0, 0.0, 2.0]])
    P = np.concatenate([inside, outside])
    f = FFD(torus, P)
    assert f.box is None and f.inside[:300].all() and not f.inside[300:].any()
    assert "3 outside" in repr(f) and "by inversion" in repr(f)
    assert np.abs(f.deform() - P).max() <= 1e-12 * 3.0
    g = f.moved(layer=("u", 1), by=(0.0, 0.0, 0.3))  # the tube's wall up
    d = g.deform()
    np.testing.assert_array_equal(d[300:], outside)  # outside: where they were
    assert np.abs(d[:300] - inside).max() > 0.1
    with pytest.raises(ValueError, match=r"points: 3 of 303 lie outside the lattice \(could not be embedded\), the first \[0.0, 0.0, 0.0\] at \[300\]"):
        FFD(torus, P, outside="raise")


def test_box_lattice_points_given_later_outside_stay():
    f = FFD.around(cloud(), shape=4, degree=3).moved(index=(1, 1, 1), by=(0.2, 0.2, 0.2))
    far = np.array([[100.0, 0, 0], [-5.0, 1.0, 1.0]])
    np.testing.assert_array_equal(f.deform(far), far)
    with pytest.raises(ValueError, match="2 of 2 lie outside the lattice"):
        FFD.around(cloud(), shape=4, degree=3, outside="raise").deform(far)


def test_points_on_faces_edges_and_corners_move():
    """PyGeM's issue 272: points on the box's faces did not move. Here the box
    is the points' own bounding box (padding 0), so its faces, edges and
    corners carry points, and every one follows the lattice."""
    g1 = np.linspace(0.0, 1.0, 5)
    grid = np.stack(np.meshgrid(g1, g1, g1, indexing="ij"), axis=-1).reshape(-1, 3)
    f = FFD.around(grid, shape=4, degree=3, padding=0.0)
    on_boundary = np.any((grid == 0) | (grid == 1), axis=1)
    assert on_boundary.sum() == 98 and np.isin(f.params[on_boundary], [0.0, 1.0]).any(axis=1).all()
    rng = np.random.default_rng(5)
    g = f.with_control_points(f.control_points + rng.normal(scale=0.05, size=f.control_points.shape))
    moved = np.linalg.norm(g.deform() - grid, axis=1)
    assert np.all(moved > 1e-4)
    np.testing.assert_allclose(g.deform(), bernstein_ffd(grid, np.zeros(3), np.eye(3), g.control_points), rtol=0, atol=1e-12)
    # the top face alone: every point on it follows a lift of the top layer
    top = grid[:, 2] == 1.0
    up = f.moved(layer=("w", -1), by=(0.0, 0.0, 0.25)).deform()
    np.testing.assert_allclose(up[top, 2], 1.25, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(up[top, :2], grid[top, :2])


# ----- requirement 5: the anchors --------------------------------------------------------------


def bernstein_ffd(X, X0, STU, P):
    """Sederberg and Parry (1986), eqs. (1)-(2): a point X = X0 + sS + tT + uU
    has s = T x U . (X - X0) / (T x U . S) (and so on), and its image is
    sum_ijk C(l,i) (1-s)^(l-i) s^i C(m,j) (1-t)^(m-j) t^j C(n,k) (1-u)^(n-k) u^k P_ijk."""
    S, T, U = STU
    D = X - X0
    s = D @ np.cross(T, U) / (S @ np.cross(T, U))
    t = D @ np.cross(S, U) / (T @ np.cross(S, U))
    u = D @ np.cross(S, T) / (U @ np.cross(S, T))
    l, m, n = (k - 1 for k in P.shape[:3])
    Bs = np.stack([comb(l, i) * (1 - s) ** (l - i) * s**i for i in range(l + 1)], axis=1)
    Bt = np.stack([comb(m, j) * (1 - t) ** (m - j) * t**j for j in range(m + 1)], axis=1)
    Bu = np.stack([comb(n, k) * (1 - u) ** (n - k) * u**k for k in range(n + 1)], axis=1)
    return np.einsum("ai,aj,ak,ijkc->ac", Bs, Bt, Bu, P)


@pytest.mark.parametrize("shape", [(2, 2, 2), (4, 4, 4), (5, 3, 4), (6, 6, 6)])
def test_bezier_lattice_agrees_with_sederberg_parry(shape):
    P = cloud(800, seed=sum(shape))
    f = FFD.around(P, shape=shape, degree=tuple(s - 1 for s in shape), padding=0.1)
    lo, hi = f.box
    # the paper's lattice P_ijk = X0 + i/l S + j/m T + k/n U is the undeformed one
    STU = np.diag(hi - lo)
    ii = [np.arange(s) / (s - 1) for s in shape]
    paper = lo + np.stack(np.meshgrid(*ii, indexing="ij"), axis=-1) * (hi - lo)
    np.testing.assert_allclose(f.control_points, paper, rtol=0, atol=1e-15 * size_of(hi))
    rng = np.random.default_rng(11)
    g = f.with_control_points(paper + rng.normal(scale=0.3, size=paper.shape))
    want = bernstein_ffd(P, lo, STU, np.asarray(g.control_points))
    assert np.abs(g.deform() - want).max() <= 1e-12 * size_of(want)


def splinepy_deformed(f, P, padding):
    """The same mesh and lattice through splinepy's FFD: the lattice given as a
    splinepy spline, the mesh scaled by splinepy into the unit cube with the
    same (absolute) padding."""
    splinepy = pytest.importorskip("splinepy")
    gustaf = pytest.importorskip("gustaf")
    s = f.lattice
    cp = np.asarray(s.control_points).transpose(2, 1, 0, 3).reshape(-1, 3)  # splinepy: u fastest
    kv = [list(k) for k in s.knots]
    if s.weights is None:
        sp = splinepy.BSpline(degrees=list(s.degree), knot_vectors=kv, control_points=cp)
    else:
        sp = splinepy.NURBS(degrees=list(s.degree), knot_vectors=kv, control_points=cp, weights=np.asarray(s.weights).transpose(2, 1, 0).reshape(-1, 1))
    size = float(np.max(P.max(axis=0) - P.min(axis=0)))
    return splinepy.FFD(mesh=gustaf.Vertices(P), spline=sp, padding=padding * size).mesh.vertices


@pytest.mark.parametrize("rational", [False, True])
def test_agrees_with_splinepy_ffd(rational):
    trimesh = pytest.importorskip("trimesh")
    sphere = trimesh.creation.icosphere(subdivisions=3)
    P = np.asarray(sphere.vertices) * (1.0, 2.0, 0.5) + (3.0, -1.0, 0.0)
    f = FFD.around(P, shape=(6, 6, 4), degree=3, padding=0.05)
    rng = np.random.default_rng(2)
    g = f.moved(index=(2, 3, 3), by=(0.0, 0.0, 0.4)).moved(mask=rng.uniform(size=f.shape) < 0.3, by=(0.1, -0.2, 0.05))
    if rational:
        g = g.with_weights(rng.uniform(0.5, 2.0, f.shape))
    want = splinepy_deformed(g, P, 0.05)
    assert np.abs(g.deform() - want).max() <= 1e-12 * size_of(want)


# ----- requirement 2: deformation ---------------------------------------------------------------


def test_moved_by_index_mask_and_layer_give_the_same_lattice():
    f = FFD.around(cloud(), shape=(5, 4, 4), degree=3)
    by = np.array([0.1, -0.2, 0.3])
    mask = np.zeros(f.shape, dtype=bool)
    mask[:, :, 2] = True
    idx = np.argwhere(mask)
    a = f.moved(layer=("w", 2), by=by)
    b = f.moved(mask=mask, by=by)
    c = f.moved(index=idx, by=by)
    d = f.moved(layer=(2, -2), by=np.broadcast_to(by, (5, 4, 3)))
    full = np.zeros(f.shape + (3,))
    full[mask] = by
    e = f.moved(mask=mask, by=full)
    for x in (b, c, d, e):
        np.testing.assert_array_equal(x.control_points, a.control_points)
    # immutable values: f is unchanged, the embedding is shared
    np.testing.assert_array_equal(f.control_points, f.reference.control_points)
    assert a.params is f.params and a.reference is f.reference
    with pytest.raises(AttributeError, match="FFD is immutable"):
        a.params = None
    # moves add up, including repeated indices
    twice = f.moved(index=[(1, 1, 1), (1, 1, 1)], by=(0.5, 0, 0))
    assert twice.control_points[1, 1, 1, 0] == pytest.approx(f.control_points[1, 1, 1, 0] + 1.0, abs=1e-15)


@pytest.mark.filterwarnings("ignore::bsolid.ffd.FoldWarning")  # a large move of one point of a coarse lattice may fold it
@settings(max_examples=30)
@given(seed=st.integers(0, 10_000), i=st.integers(0, 5), j=st.integers(0, 4), k=st.integers(0, 3), degree=st.integers(1, 3))
def test_moving_a_control_point_moves_only_points_in_its_support(seed, i, j, k, degree):
    P = np.random.default_rng(seed).uniform(0, 1, (400, 3))
    f = FFD.around(P, shape=(6, 5, 4), degree=degree, padding=0.02)
    by = np.array([0.3, -0.1, 0.2])
    g = f.moved(index=(i, j, k), by=by)
    delta = g.deform() - f.deform()
    # a B-spline lattice: the displacement is N_i(u) N_j(v) N_k(w) by
    u = f.params
    N = np.ones(len(P))
    for d, idx in enumerate((i, j, k)):
        N *= bsolid.basis(degree, f.lattice.knots[d], idx, u[:, d])
    np.testing.assert_allclose(delta, N[:, None] * by, rtol=0, atol=1e-14)
    outside_support = N == 0
    assert np.all(delta[outside_support] == 0)  # bit for bit where it has no support
    assert np.all(np.linalg.norm(delta[N > 1e-9], axis=1) > 0)


def test_with_weights_pulls_toward_the_heavier_control_point():
    P = cloud(2000, seed=4)
    f = FFD.around(P, shape=5, degree=3)
    W = np.ones(f.shape)
    W[2, 2, 2] = 8.0
    g = f.with_weights(W)
    assert g.lattice.rational and g.weights[2, 2, 2] == 8.0
    c = f.control_points[2, 2, 2]
    before, after = np.linalg.norm(P - c, axis=1), np.linalg.norm(g.deform() - c, axis=1)
    assert np.all(after <= before + 1e-12) and np.mean(after < before - 1e-6) > 0.5
    # unit weights: the B-spline again; None removes them
    np.testing.assert_allclose(f.with_weights(np.ones(f.shape)).deform(), P, rtol=0, atol=1e-12 * size_of(P))
    assert f.with_weights(W).with_weights(None).weights is None


def numeric_jacobian(f, X, h=1e-6):
    cols = []
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        cols.append((f.deform(X + e) - f.deform(X - e)) / (2 * h))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("kind", ["box", "nurbs box", "torus"])
def test_normals_and_determinant_follow_the_jacobian(kind):
    rng = np.random.default_rng(8)
    if kind == "torus":
        lattice = shapes.torus(2.0, 1.0)
        X = lattice.evaluate(rng.uniform([0.2, 0, 0], [0.9, 1, 1], (60, 3)))
        f = FFD(lattice, X)
    else:
        X = rng.uniform(0.1, 0.9, (60, 3))
        f = FFD.around(X, shape=5, degree=3, padding=0.1)
    noise = rng.normal(scale=0.05, size=f.control_points.shape)
    if kind == "torus":
        noise[0] = 0  # the tube's centre circle stays collapsed (moving its points apart would fold the lattice)
    g = f.with_control_points(f.control_points + noise)
    if kind == "nurbs box":
        g = g.with_weights(rng.uniform(0.7, 1.5, f.shape))
    M = numeric_jacobian(g, X) if kind != "torus" else None
    n = rng.normal(size=X.shape)
    m = g.deform_normals(n)
    np.testing.assert_allclose(np.linalg.norm(m, axis=1), 1.0, rtol=0, atol=1e-14)
    if M is None:
        _, _, J, Jr = g._jacobians(None)
        M = J @ np.linalg.inv(Jr)
    # a tangent t (n . t = 0) maps to M t, and the new normal is orthogonal to it
    t1 = np.cross(n, rng.normal(size=X.shape))
    t2 = np.cross(n, t1)
    for t in (t1, t2):
        Mt = np.einsum("aij,aj->ai", M, t)
        cos = np.einsum("ai,ai->a", m, Mt) / np.linalg.norm(Mt, axis=1)
        assert np.abs(cos).max() <= (1e-8 if kind != "torus" else 1e-12)
    # and on the same side as M^-T n
    want = np.linalg.solve(np.transpose(M, (0, 2, 1)), n[..., None])[..., 0]
    assert np.all(np.einsum("ai,ai->a", m, want) > 0)
    np.testing.assert_allclose(g.jacobian_determinant(), np.linalg.det(M), rtol=1e-7 if kind != "torus" else 1e-12)


def test_points_on_a_collapsed_axis_do_not_break_normals():
    """On a torus lattice's centre circle J_ref is singular: normals still come
    out unit (or zero), det M is not finite there, nothing raises."""
    torus = shapes.torus(2.0, 1.0)
    X = torus.evaluate([[0.0, 0.3, 0.2], [0.5, 0.3, 0.2]])
    g = FFD(torus, X).moved(layer=("u", 1), by=(0.0, 0.0, 0.2))
    m = g.deform_normals(np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]))
    assert np.all(np.isfinite(m)) and np.linalg.norm(m[1]) == pytest.approx(1.0, abs=1e-14)
    assert np.isfinite(g.jacobian_determinant()[1])


def test_fold_warns_once_and_still_deforms():
    P = cloud(300)
    f = FFD.around(P, shape=4, degree=2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        f.deform()
        f.moved(index=(1, 1, 1), by=(0.1, 0.1, 0.1)).deform()
        assert not f.moved(index=(1, 1, 1), by=(0.1, 0.1, 0.1)).folds()
    lo, hi = f.box
    folded = f.moved(layer=("u", 0), by=(1.8 * (hi[0] - lo[0]), 0, 0))  # the first layer pushed past the last
    assert folded.folds()
    with pytest.warns(FoldWarning, match=r"the deformed lattice folds \(det J changes sign in \d+ of \d+ knot-span cells") as rec:
        out = folded.deform()
    assert rec[0].filename == __file__  # the warning points at the caller's line
    assert out.shape == P.shape and np.isfinite(out).all()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        folded.deform()  # once per FFD
    assert np.any(folded.jacobian_determinant() <= 0)
    mirrored = f.with_control_points(2 * f.control_points.mean(axis=(0, 1, 2)) - f.control_points)  # a point reflection: inside out
    with pytest.warns(FoldWarning, match="inside out"):
        mirrored.deform()


# ----- requirement 3: meshes ----------------------------------------------------------------


@pytest.mark.parametrize("ext", [".stl", ".obj", ".ply", ".off", ".vtu", ".vtk", ".glb", ".gltf"])
def test_mesh_formats_keep_topology_and_vertex_order(tmp_path, ext):
    trimesh = pytest.importorskip("trimesh")
    pytest.importorskip("meshio")
    sphere = trimesh.creation.icosphere(subdivisions=2)
    V, F = np.asarray(sphere.vertices), np.asarray(sphere.faces)
    bent = FFD.around(V, shape=5, degree=3).moved(layer=("w", 4), by=(0.3, 0, 0.2)).deform()
    path = tmp_path / f"bent{ext}"
    ffd.write_mesh(path, (bent, F))
    back = ffd.read_mesh(path)
    f32 = ext in (".stl", ".glb", ".gltf")
    tol = 1e-7 if f32 else 0.0
    if ext == ".stl":  # no vertex list: the corners of each triangle, in order
        np.testing.assert_allclose(back.points[back.cells], bent[F], rtol=0, atol=tol)
        # the vertices numbered as the triangles first use them: the same again after a second round trip
        ffd.write_mesh(tmp_path / "again.stl", back)
        again = ffd.read_mesh(tmp_path / "again.stl")
        np.testing.assert_array_equal(again.cells, back.cells)
        np.testing.assert_array_equal(again.points, back.points)
    else:
        np.testing.assert_array_equal(back.cells, F)
        np.testing.assert_allclose(back.points, bent, rtol=0, atol=tol)
    assert back.is_closed() and back.is_oriented()
    assert back.volume() == pytest.approx(bsolid.TriangleMesh(bent, F).volume(), rel=1e-6 if f32 else 1e-14)


def test_volume_before_and_after_follows_the_jacobian():
    trimesh = pytest.importorskip("trimesh")
    sphere = trimesh.creation.icosphere(subdivisions=4)
    V, F = np.asarray(sphere.vertices), np.asarray(sphere.faces)
    f = FFD.around(V, shape=4, degree=3, padding=0.1)
    lo, hi = f.box
    # a stretch by 2 in z: the lattice's z coordinates doubled about the centre, volume times 2
    cp = np.array(f.control_points)
    cp[..., 2] = 2 * cp[..., 2]
    g = f.with_control_points(cp)
    before, after = bsolid.TriangleMesh(V, F).volume(), bsolid.TriangleMesh(g.deform(), F).volume()
    assert after == pytest.approx(2 * before, rel=1e-13)
    np.testing.assert_allclose(g.jacobian_determinant(), 2.0, rtol=1e-13)


def test_scene_draws_triangle_meshes_in_every_form(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    sphere = trimesh.creation.icosphere(subdivisions=1)
    V, F = np.asarray(sphere.vertices), np.asarray(sphere.faces)
    f = FFD.around(V, shape=4, degree=3)
    scene = plot.Scene().add(plot.Lattice(f.lattice)).add(sphere).add((V + 3, F)).add(bsolid.TriangleMesh(V - 3, F), edgecolor="black")
    faces, lines, points = scene._primitives()
    assert [Fc.shape for Fc, _, _ in faces] == [(len(F), 3, 3)] * 3
    assert len(lines) == 4 * 4 * 3 and len(points) == 1  # the lattice: 48 polylines and its points
    assert isinstance(scene.items[1][0], bsolid.TriangleMesh)
    out = scene.save(tmp_path / "s.png")
    assert os.path.getsize(out) > 1000
    with pytest.raises(ValueError, match=r"cells must index the 42 points, got 100 at \[0, 0\]"):
        plot.Scene().add((V, F + 100))


# ----- lattice files ---------------------------------------------------------------------------


def test_lattice_file_round_trip(tmp_path):
    P = cloud()
    f = FFD.around(P, shape=(5, 4, 4), degree=3).moved(index=(2, 2, 2), by=(0.3, 0.1, -0.2))
    ffd.save(tmp_path / "lat.json", f)
    g = ffd.load(tmp_path / "lat.json", P)
    assert g.box is not None and g.lattice == f.lattice
    np.testing.assert_array_equal(g.deform(), f.deform())
    t = FFD(shapes.torus(), shapes.torus().evaluate([[0.5, 0.2, 0.3]])).moved(index=(1, 0, 0), by=(0, 0, 0.2))
    ffd.save(tmp_path / "torus.json", t)
    h = ffd.load(tmp_path / "torus.json", t.points)
    assert h.box is None and h.reference == t.reference
    np.testing.assert_allclose(h.deform(), t.deform(), rtol=0, atol=1e-13)


# ----- bad input ---------------------------------------------------------------------------------


GOOD = cloud(20)
FLAT = np.column_stack([GOOD[:, :2], np.zeros(20)])


def test_flat_points_get_a_box_from_the_padding():
    f = FFD.around(FLAT, shape=4, degree=3, padding=0.05)
    lo, hi = f.box
    assert hi[2] - lo[2] == pytest.approx(0.1 * np.ptp(FLAT, axis=0).max())
    assert np.abs(f.deform() - FLAT).max() <= 1e-12 * size_of(FLAT)


@pytest.mark.parametrize(
    "call, error, match",
    [
        (lambda: FFD.around(np.zeros((0, 3))), ValueError, r"points must hold at least one point, got none \(an empty mesh\?\)"),
        (lambda: FFD.around(np.where(np.arange(60).reshape(20, 3) == 31, np.nan, GOOD)), ValueError, r"points must be finite, got \[.*nan.*\] at \[10\]"),
        (lambda: FFD.around(np.where(np.arange(60).reshape(20, 3) == 5, np.inf, GOOD)), ValueError, r"points must be finite, got \[.*inf\] at \[1\]"),
        (lambda: FFD.around(GOOD[:, :2]), ValueError, r"points must have shape \(N, 3\), got shape \(20, 2\)"),
        (lambda: FFD.around(np.ones((5, 3))), ValueError, r"points must not all coincide, got 5 point\(s\) at \[1.0, 1.0, 1.0\]: no box around them"),
        (lambda: FFD.around(FLAT, padding=0), ValueError, r"points are flat in z \(zero extent\) and padding is 0: give padding > 0"),
        (lambda: FFD.around(GOOD, padding=-0.1), ValueError, r"padding must be a finite number of at least 0, got -0.1"),
        (lambda: FFD.around(GOOD, shape=(6, 3, 6), degree=3), ValueError,
         r"shape must be at least degree \+ 1 in every direction: the v-direction has 3 control points and degree 3, so it needs at least 4"),
        (lambda: FFD.around(GOOD, shape=(4, 4), degree=3), ValueError, r"shape must be one integer or three \(u, v, w\), got 2 values"),
        (lambda: FFD.around(GOOD, degree=0), ValueError, r"degree must be from 1 to \d+ in every direction, got 0 in the u-direction"),
        (lambda: FFD.around(GOOD, shape=10**6, degree=1), ValueError, r"shape: a lattice of 1000000 x 1000000 x 1000000 control points would need 24000000000000000000 bytes, above the limit"),
        (lambda: FFD.around(GOOD, outside="drop"), ValueError, r"outside must be 'keep' or 'raise', got 'drop'"),
        (lambda: FFD(shapes.torus().boundary()[0]), TypeError, r"solid must be a BSplineSolid \(the lattice\), got BSplineSurface"),
        (lambda: FFD(bsolid.BSplineSolid(np.zeros((2, 2, 2, 2)), degree=1)), ValueError, r"the lattice must be a solid in 3-D, got control points of 2 coordinates"),
        (lambda: FFD(FFD.around(GOOD, shape=3, degree=2).moved(layer=("u", 0), by=(9, 0, 0)).lattice), ValueError, r"the lattice is folded \(det J changes sign"),
        (lambda: FFD(shapes.box()).deform(), ValueError, r"points: this FFD has no embedded points; give them here or to FFD\(solid, points\)"),
        (lambda: FFD.around(GOOD).moved(index=(4, 0, 0), by=(1, 0, 0)), ValueError, r"index \(4, 0, 0\) is outside the lattice of shape \(4, 4, 4\)"),
        (lambda: FFD.around(GOOD).moved(index=(1.0, 0, 0), by=(1, 0, 0)), ValueError, r"index must be 3 integers"),
        (lambda: FFD.around(GOOD).moved(index=(1, 0, 0), by=(1, 0)), ValueError, r"by must have shape \(3,\) or \(1, 3\)"),
        (lambda: FFD.around(GOOD).moved(index=(1, 0, 0), by=(np.nan, 0, 0)), ValueError, r"by must be finite"),
        (lambda: FFD.around(GOOD).moved(layer=("x", 0), by=(1, 0, 0)), ValueError, r"layer's direction must be 'u', 'v' or 'w' \(or 0, 1, 2\), got 'x'"),
        (lambda: FFD.around(GOOD).moved(layer=("w", 4), by=(1, 0, 0)), ValueError, r"layer \('w', 4\) is outside the lattice: the w-direction has 4 control points"),
        (lambda: FFD.around(GOOD).moved(mask=np.ones((4, 4)), by=(1, 0, 0)), ValueError, r"mask must be a boolean array of the lattice's shape \(4, 4, 4\)"),
        (lambda: FFD.around(GOOD).moved(by=(1, 0, 0)), TypeError, r"moved\(\) takes exactly one of index=, mask=, layer=, got none"),
        (lambda: FFD.around(GOOD).moved(index=(0, 0, 0), layer=("u", 0), by=(1, 0, 0)), TypeError, r"got index=, layer="),
        (lambda: FFD.around(GOOD).with_control_points(np.zeros((4, 4, 3, 3))), ValueError, r"control_points must have the lattice's shape \(4, 4, 4, 3\), got shape \(4, 4, 3, 3\)"),
        (lambda: FFD.around(GOOD).with_weights(np.ones((4, 4))), ValueError, r"weights must have the lattice's shape \(4, 4, 4\), got shape \(4, 4\)"),
        (lambda: FFD.around(GOOD).with_weights(-np.ones((4, 4, 4))), ValueError, r"weight"),
        (lambda: FFD.around(GOOD).deform_normals(np.ones((3, 3))), ValueError, r"normals must have the points' shape \(20, 3\), got shape \(3, 3\)"),
    ],
)
def test_bad_input(call, error, match):
    with pytest.raises(error, match=match):
        call()


def test_mesh_files_that_do_not_load(tmp_path):
    pytest.importorskip("meshio")
    bad = tmp_path / "broken.stl"
    bad.write_bytes(b"solid x\nfacet normal 0 0\nnot an stl at all")
    with pytest.raises(bsolid.FileFormatError, match=rf"^{bad}: not a readable STL mesh"):
        ffd.read_mesh(bad)
    with pytest.raises(bsolid.FileFormatError, match=r"no such file"):
        ffd.read_mesh(tmp_path / "missing.obj")
    with pytest.raises(ValueError, match=r"path must end in \.stl, \.obj"):
        ffd.read_mesh(tmp_path / "x.txt")
    empty = tmp_path / "points.vtu"
    import meshio

    meshio.Mesh(np.zeros((3, 3)), [("vertex", np.arange(3)[:, None])]).write(empty)
    with pytest.raises(bsolid.FileFormatError, match=r"the file holds no triangles \(3 points\)"):
        ffd.read_mesh(empty)
    with pytest.raises(ValueError, match="nothing to write"):
        ffd.write_mesh(tmp_path / "e.stl", (np.zeros((0, 3)), np.zeros((0, 3), dtype=int)))
    assert not (tmp_path / "e.stl").exists()


# ----- requirement 4: the command line ----------------------------------------------------------

import subprocess  # noqa: E402
import sys  # noqa: E402

from bsolid import cli  # noqa: E402


def bsolid_cli(*args):
    return subprocess.run([sys.executable, "-m", "bsolid.cli", *map(str, args)], capture_output=True, text=True, timeout=300)


@pytest.fixture
def sphere_stl(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    pytest.importorskip("meshio")
    s = trimesh.creation.icosphere(subdivisions=3)
    path = tmp_path / "part.stl"
    ffd.write_mesh(path, (np.asarray(s.vertices) * (2.0, 1.0, 0.5), np.asarray(s.faces)))
    return path


def test_cli_lattice_edit_deform(sphere_stl, tmp_path):
    for cmd in ("lattice", "deform"):
        r = bsolid_cli(cmd, "--help")
        assert r.returncode == 0 and f"usage: bsolid {cmd}" in r.stdout
    lat = tmp_path / "lattice.json"
    r = bsolid_cli("lattice", sphere_stl, "--shape", 6, 6, 4, "-o", lat)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    assert r.stdout.startswith(f"wrote {lat}: a 6 x 6 x 4 lattice of degree 3, 3, 3 around the 642 vertices")
    # edit the lattice file as an editor would: another control net, the same file otherwise
    model = bsolid.load_model(lat)
    lattice = model[0].spline
    cp = np.array(lattice.control_points)
    cp[2, 3, 3] += (0.0, 0.0, 0.4)
    edited = bsolid.BSplineSolid(cp, degree=lattice.degree, knots=[list(k) for k in lattice.knots])
    bsolid.save(lat, [bsolid.io.Entry("lattice", edited)], metadata=model.metadata)
    out = tmp_path / "bent.ply"
    r = bsolid_cli("deform", sphere_stl, "--lattice", lat, "-o", out)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    assert r.stdout.startswith(f"wrote {out}: 642 vertices, 1280 triangles; volume before ") and ", after " in r.stdout
    before, after = (float(x.split(",")[0]) for x in r.stdout.strip().split("volume before ")[1].split(", after "))
    mesh, bent = ffd.read_mesh(sphere_stl), ffd.read_mesh(out)
    assert before == pytest.approx(mesh.volume(), rel=1e-11) and after == pytest.approx(bent.volume(), rel=1e-11) and after > before
    # the same as in Python, the topology and vertex order kept
    want = FFD.around(mesh.points, shape=(6, 6, 4), degree=3, padding=0.05).moved(index=(2, 3, 3), by=(0, 0, 0.4)).deform()
    np.testing.assert_array_equal(bent.cells, mesh.cells)
    np.testing.assert_allclose(bent.points, want, rtol=0, atol=1e-13)


def test_cli_deform_by_a_torus_lattice_reports_points_outside(tmp_path):
    pytest.importorskip("meshio")
    torus = shapes.torus(2.0, 1.0)
    V = torus.evaluate(np.random.default_rng(0).uniform([0, 0, 0], [0.9, 1, 1], (30, 3)))
    V = np.concatenate([V, [[0.0, 0.0, 0.0]]])
    F = np.array([[0, 1, 2], [2, 3, 30]])
    mesh = tmp_path / "m.obj"
    ffd.write_mesh(mesh, (V, F))
    f = FFD(torus).moved(layer=("u", 1), by=(0, 0, 0.5))
    ffd.save(tmp_path / "t.json", f)
    r = bsolid_cli("deform", mesh, "--lattice", tmp_path / "t.json", "-o", tmp_path / "out.vtu")
    assert r.returncode == 0, r.stderr
    assert "31 vertices, 2 triangles; 1 outside the lattice, left where they were; volume before none (the surface is not closed)" in r.stdout
    back = ffd.read_mesh(tmp_path / "out.vtu")
    np.testing.assert_array_equal(back.points[30], [0.0, 0.0, 0.0])
    np.testing.assert_allclose(back.points[:30], f.deform(V[:30]), rtol=0, atol=1e-13)
    r = bsolid_cli("deform", mesh, "--lattice", tmp_path / "t.json", "-o", tmp_path / "no.vtu", "--outside", "raise")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "1 of 31 lie outside the lattice" in r.stderr
    assert not (tmp_path / "no.vtu").exists()


def test_cli_fold_is_a_warning(sphere_stl, tmp_path):
    f = FFD.around(ffd.read_mesh(sphere_stl).points, shape=4, degree=2)
    lo, hi = f.box
    ffd.save(tmp_path / "fold.json", f.moved(layer=("u", 0), by=(2 * (hi[0] - lo[0]), 0, 0)))
    r = bsolid_cli("deform", sphere_stl, "--lattice", tmp_path / "fold.json", "-o", tmp_path / "f.stl")
    assert r.returncode == 0 and (tmp_path / "f.stl").exists()
    assert r.stderr.startswith("bsolid deform: warning: the deformed lattice folds") and r.stderr.count("\n") == 1


def test_cli_progress_on_a_terminal(sphere_stl, tmp_path, monkeypatch):
    seen = []

    class Bar:
        def __call__(self, done, total, what):
            seen.append((done, total))

    monkeypatch.setattr(cli, "_Progress", Bar)
    monkeypatch.setattr(cli, "_DEFORM_BLOCK", 100)
    assert cli.main(["lattice", str(sphere_stl), "-o", str(tmp_path / "l.json")]) == 0
    assert cli.main(["deform", str(sphere_stl), "--lattice", str(tmp_path / "l.json"), "-o", str(tmp_path / "b.obj")]) == 0
    assert seen == [(k, 642) for k in range(0, 642, 100)] + [(642, 642)]


def _write(path, text):
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "make, args, message",
    [
        (lambda d: _write(d / "empty.obj", "# nothing\n"), ["lattice"], r"empty.obj: the mesh is empty \(no points\)"),
        (lambda d: _write(d / "nan.obj", "v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n"), ["lattice"], r"points must be finite"),
        (lambda d: _write(d / "inf.off", "OFF\n3 1 0\n0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n"), ["lattice"], r"points must be finite"),
        (lambda d: _write(d / "flat.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), ["lattice", "--padding", "0"], r"points are flat in z \(zero extent\) and padding is 0"),
        (lambda d: _write(d / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 1\nf 1 2 3\n"), ["lattice", "--shape", "3", "--degree", "3"], r"shape must be at least degree \+ 1"),
        (lambda d: _write(d / "broken.stl", "solid x\nfacet normal 0 0\ngarbage"), ["lattice"], r"broken.stl: not a readable STL mesh"),
        (lambda d: d / "missing.ply", ["lattice"], r"missing.ply: no such file"),
        (lambda d: _write(d / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 1\nf 1 2 3\n"), ["lattice", "--shape", "100000"], r"--shape takes numbers from 1 to 1000 on the command line, got 100000"),
        (lambda d: _write(d / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 1\nf 1 2 3\n"), ["deform", "--lattice", "SURFACE"], r"the lattice must be a solid in 3-D, got BSplineSurface"),
        (lambda d: _write(d / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 1\nf 1 2 3\n"), ["deform", "--lattice", "NOTJSON"], r"NOTJSON|not UTF-8|malformed JSON"),
    ],
)
def test_cli_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, make, args, message):
    pytest.importorskip("meshio")
    mesh = make(tmp_path)
    bsolid.save(tmp_path / "surface.json", shapes.torus().boundary()[0])
    (tmp_path / "notjson.json").write_text("{ no")
    args = [str(tmp_path / "surface.json") if a == "SURFACE" else str(tmp_path / "notjson.json") if a == "NOTJSON" else a for a in args]
    out = tmp_path / ("out.json" if args[0] == "lattice" else "out.stl")
    r = bsolid_cli(args[0], mesh, *args[1:], "-o", out)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert r.stderr.count("\n") == 1 and r.stderr.startswith(f"bsolid {args[0]}: "), r.stderr
    import re

    assert re.search(message, r.stderr), r.stderr
    assert not out.exists() and r.stdout == ""


def test_benchmark_checks_agree_on_small_sizes():
    """benchmarks/ffd.py --quick: splinepy's FFD agrees with bsolid on the
    benchmark's own data (no timing is asserted)."""
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "benchmarks"))
    pytest.importorskip("splinepy")
    import importlib

    bench = importlib.import_module("ffd")
    assert bench.__file__.endswith(os.path.join("benchmarks", "ffd.py"))
    _, checks = bench.case_deform(3000, quick=True)
    assert all(err <= 1e-12 * 10 for _, _, err in checks)
    assert bench.case_torus(200)["not converged"] == 0


FUZZ_MESH = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n"


@settings(max_examples=40)
@given(st.lists(st.sampled_from(["lattice", "deform", "m.obj", "l.json", "o.stl", "o.txt", "x", "-o", "--lattice", "--shape", "--degree",
                                 "--padding", "--outside", "keep", "raise", "0", "1", "3", "-2", "1e309", "nan", "2000", "4", "--help"]),
                max_size=10))
def test_cli_fuzz_never_raises(tmp_path_factory, argv):
    """Arbitrary command lines of lattice and deform: an exit code, never a traceback."""
    d = tmp_path_factory.mktemp("fuzz")
    (d / "m.obj").write_text(FUZZ_MESH)
    cwd = os.getcwd()
    os.chdir(d)
    try:
        import contextlib
        import io

        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            try:
                rc = cli.main(argv)
            except SystemExit as exc:
                rc = exc.code
    finally:
        os.chdir(cwd)
    assert rc in (0, 1, 2)
