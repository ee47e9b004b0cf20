"""Meshes: counts and topology of known grids, positive cell volumes,
watertight boundaries of closed solids, exports read back by meshio; the weld
rule (seams where the solid continues, collapsed lines, nothing else, with
tolerances relative to each direction) on slender, scaled and folded solids."""

from collections import Counter

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

import bsolid
from bsolid import paper, shapes


def _edges_count(quads, tris):
    e = Counter()
    for f in list(quads) + list(tris):
        f = list(f)
        for a, b in zip(f, f[1:] + f[:1]):
            e[tuple(sorted((a, b)))] += 1
    return e


def _enclosed_volume(points, quads, tris):
    t = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]], tris]) if len(quads) else tris
    p = points
    return np.einsum("ij,ij->i", p[t[:, 0]], np.cross(p[t[:, 1]], p[t[:, 2]])).sum() / 6


@pytest.mark.parametrize("l, m, n", [(2, 2, 2), (3, 4, 5), (5, 35, 5)])
def test_make_polyhedrons_counts(l, m, n):
    g = np.stack(np.meshgrid(np.arange(l), np.arange(m), np.arange(n), indexing="ij"), axis=-1).astype(float)
    h = bsolid.make_polyhedrons(g)
    assert h.points.shape == (l * m * n, 3)  # shared, not 8 per cell as in the paper
    assert h.cells.shape == ((l - 1) * (m - 1) * (n - 1), 8)
    assert h.faces().shape == ((l - 1) * (m - 1) * (n - 1), 6, 4)
    q = h.boundary()
    assert len(q) == 2 * ((l - 1) * (m - 1) + (m - 1) * (n - 1) + (l - 1) * (n - 1))
    np.testing.assert_allclose(h.cell_volumes(), 1.0)
    assert set(_edges_count(q, []).values()) == {2}
    assert abs(_enclosed_volume(h.points, q, np.zeros((0, 3), int)) - (l - 1) * (m - 1) * (n - 1)) < 1e-9


def test_vtk_vertex_order_and_faces():
    g = np.stack(np.meshgrid([0.0, 1], [0.0, 1], [0.0, 1], indexing="ij"), axis=-1)
    h = bsolid.make_polyhedrons(g)
    np.testing.assert_array_equal(h.points[h.cells[0]], [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]])
    # each face's normal points out of the cube
    for f in h.faces()[0]:
        p = h.points[f]
        n = np.cross(p[1] - p[0], p[2] - p[0])
        assert n @ (p.mean(axis=0) - 0.5) > 0


def test_make_mesh_counts_and_boundary_edges():
    g = np.stack(np.meshgrid(np.arange(4.0), np.arange(3.0), indexing="ij"), axis=-1)
    q = bsolid.make_mesh(g)
    assert q.points.shape == (12, 2) and q.cells.shape == (6, 4)
    assert len(q.boundary()) == 2 * (3 + 2)
    assert len(q.triangles()) == 12
    ring = bsolid.make_mesh(paper.sample(paper.ring_surface(), (35, 5)))
    assert ring.cells.shape == (34 * 4, 4)


@pytest.mark.parametrize(
    "make",
    [shapes.box, shapes.cylinder, lambda: shapes.cylinder(inner_radius=0), shapes.torus, shapes.sphere,
     lambda: shapes.sphere(inner_radius=0.4), lambda: shapes.cylinder().clamped(), lambda: shapes.helix(tolerance=1e-2)],
    ids=["box", "hollow-cylinder", "solid-cylinder", "torus", "ball", "shell", "clamped-cylinder", "helix"],
)
def test_closed_solids_have_watertight_outward_boundaries(make):
    s = make()
    m = s.mesh()
    quads, tris = m.boundary_faces()
    counts = _edges_count(quads, tris)
    assert set(counts.values()) == {2}, "every boundary edge is shared by exactly two faces"
    # no degenerate faces: all triangles and quads have distinct vertices and area
    for f in list(quads) + list(tris):
        assert len(set(f)) == len(f)
    vol = _enclosed_volume(m.points, quads, tris)
    assert vol > 0  # outward
    assert abs(vol - s.volume()) < 0.05 * s.volume()  # within the sampling error
    v = m.cell_volumes()
    assert (v > 0).all(), "every cell of a valid solid has positive volume"
    assert abs(v.sum() - s.volume()) < 0.05 * s.volume()


def test_default_samples_include_the_knots_and_plot_points_follow_the_paper():
    s = shapes.torus()
    m = s.mesh()
    uvw = m.point_data["uvw"]
    for d in range(3):
        ks = np.unique(s.knots[d][s.degree[d]:len(s.knots[d]) - s.degree[d]])
        if s.closed[d]:
            ks = ks[:-1]  # the end of a closed direction is its start (the seam is merged)
        for k in ks:
            assert np.any(np.isclose(uvw[:, d], k, atol=0, rtol=0)), f"knot {k} of direction {d} is sampled"
    r = paper.ring_solid().mesh(plot_points=paper.RING_SOLID_PLOT_POINTS)
    assert len(r.points) == 5 * 35 * 5 - 5 * 5 and len(r.cells) == 4 * 34 * 4  # the ring seam is welded
    assert set(_edges_count(*r.boundary_faces()).values()) == {2}
    assert "det_J" in r.point_data and r.point_data["uvw"].shape == (len(r.points), 3)
    np.testing.assert_allclose(r.point_data["det_J"], paper.ring_solid().jacobian_determinant(r.point_data["uvw"]), rtol=1e-12, atol=1e-12)


def test_surface_mesh_and_curve_samples():
    surf = paper.ring_surface()
    m = surf.mesh(plot_points=(35, 5))
    # the ring's first and last control rows coincide: its seam is welded
    assert len(m.points) == 35 * 5 - 5 and m.point_data["uv"].shape == (170, 2)
    assert len(m.boundary()) == 2 * 34  # only the inner and outer rims remain
    c = paper.curve_2d()
    pts = c.sample()
    np.testing.assert_array_equal(pts[0], [0, 0])
    np.testing.assert_array_equal(pts[-1], [5, 1])
    assert c.sample(plot_points=7).shape == (7, 2)
    with pytest.raises(ValueError, match="plot_points must be at least 2"):
        c.sample(plot_points=1)


def test_meshio_round_trip(tmp_path):
    meshio = pytest.importorskip("meshio")
    s = shapes.torus()
    m = s.mesh()
    path = tmp_path / "torus.vtu"
    m.to_meshio().write(path)
    back = meshio.read(path)
    np.testing.assert_array_equal(back.points, m.points)
    np.testing.assert_array_equal(back.cells_dict["hexahedron"], m.cells)
    np.testing.assert_array_equal(back.point_data["det_J"], m.point_data["det_J"])


@pytest.mark.parametrize(
    "call, exc, match",
    [
        (lambda: bsolid.make_polyhedrons(np.zeros((2, 2, 3))), ValueError, r"grid for make_polyhedrons must have shape \(l, m, n, 3\), got shape \(2, 2, 3\)"),
        (lambda: bsolid.make_mesh(np.zeros((1, 3, 2))), ValueError, r"^grid must have 2 or 3 axes of at least 2 points each, got shape \(1, 3\)$"),
        (lambda: bsolid.make_mesh(np.full((2, 2, 2), np.nan)), ValueError, r"must be finite"),
        (lambda: shapes.box().mesh(plot_points=(1, 2, 2)), ValueError, r"^plot_points must be at least 2, got 1$"),
        (lambda: shapes.box().mesh(plot_points=(2, 2)), ValueError, r"plot_points must be one value or one per direction \(3\), got 2 values"),
    ],
)
def test_bad_input(call, exc, match):
    with pytest.raises(exc, match=match):
        call()


# ----- welding: only seams where the solid continues, and collapsed faces -------------


def _directed_edges(faces):
    d = Counter()
    for f in faces:
        f = [int(x) for x in f]
        for a, b in zip(f, f[1:] + f[:1]):
            d[(a, b)] += 1
    return d


def _closed_and_oriented(quads, tris):
    """Every edge in exactly two faces, traversed once each way (consistently oriented)."""
    faces = list(quads) + list(tris)
    d = _directed_edges(faces)
    undirected = _edges_count(quads, tris)
    return bool(faces) and set(undirected.values()) == {2} and all(d[(b, a)] == 1 for (a, b) in d)


def _enclosed_volume_about(points, quads, tris):
    """The divergence theorem's volume, about the points' mean (so that a small
    solid far from the origin does not lose it to cancellation)."""
    return _enclosed_volume(points - points.mean(axis=0), quads, tris)


@pytest.mark.parametrize("size", [(1e6, 1e-5, 1e-5), (1e-5, 1e6, 1e-5), (1e-5, 1e-5, 1e6), (1e8, 1e-8, 1.0)])
@pytest.mark.parametrize("pp", [None, (5, 2, 3)])
def test_slender_box_keeps_its_points_and_its_boundary(size, pp):
    s = shapes.box(size=size)
    m = s.mesh(plot_points=pp)
    a, b, c = (2, 2, 2) if pp is None else pp
    assert len(m.points) == a * b * c  # every corner of every cell layer
    assert len(m.cells) == (a - 1) * (b - 1) * (c - 1)
    quads, tris = m.boundary_faces()
    assert len(tris) == 0
    assert len(quads) == 2 * ((a - 1) * (b - 1) + (b - 1) * (c - 1) + (a - 1) * (c - 1))
    assert _closed_and_oriented(quads, tris) and m.is_closed()
    np.testing.assert_allclose(_enclosed_volume_about(m.points, quads, tris), np.prod(size), rtol=1e-9)
    np.testing.assert_allclose(m.cell_volumes().sum(), np.prod(size), rtol=1e-9)


def test_slender_box_exports_a_closed_stl(tmp_path):
    meshio = pytest.importorskip("meshio")
    from bsolid import io

    path = tmp_path / "slender.stl"
    io.export_mesh(path, shapes.box(size=(1e6, 1e-5, 1e-5)))
    tri = meshio.read(path).cells_dict["triangle"]
    assert len(tri) == 12


@pytest.mark.parametrize(
    "make, plot_points",
    [(paper.first_example, None), (paper.first_example, (4, 4, 4)), (paper.nurbs_example, paper.NURBS_PLOT_POINTS)],
    ids=["first-example", "first-example-4", "nurbs-example"],
)
def test_folded_solid_keeps_its_boundary(make, plot_points):
    # In[34] is symmetric in v and w: the v0 and v1 faces coincide, and so do the
    # two halves of every other face, all with the SAME outward side, so nothing is
    # a seam and nothing may be glued away: the boundary is the whole parameter box's.
    s = make()
    m = s.mesh(plot_points=plot_points)
    n = m.node_to_point.shape  # the sample grid
    a, b, c = (k - 1 for k in n)
    assert len(m.points) == n[0] * n[1] * n[2]
    quads, tris = m.boundary_faces()
    assert len(tris) == 0
    assert len(quads) == 2 * (a * b + b * c + a * c)
    assert len(m.boundary()) == len(quads)
    assert _closed_and_oriented(quads, tris) and m.is_closed()


def test_folded_solid_exports_its_boundary(tmp_path):
    meshio = pytest.importorskip("meshio")
    from bsolid import io

    path = tmp_path / "fe.stl"
    io.export_mesh(path, paper.first_example(), plot_points=(5, 5, 5))
    assert len(meshio.read(path).cells_dict["triangle"]) == 2 * 2 * 3 * 16


@pytest.mark.parametrize(
    "make",
    [
        lambda: shapes.cylinder(radius=1e3, inner_radius=5e2, height=1e-7),  # a thin disc
        lambda: shapes.cylinder(radius=1e-3, inner_radius=0, height=1e4),  # a needle with a collapsed axis
        lambda: shapes.torus(radius=1e3, tube_radius=1e-6),
        lambda: shapes.sphere(radius=1e-4, center=(1e6, 0, 0)),  # a small ball far out, collapsed poles and centre
        lambda: shapes.sphere(radius=1e-4, inner_radius=5e-5, center=(0, 1e6, 0)),
        lambda: shapes.cylinder(radius=1e-4, inner_radius=5e-5, height=1e-4).clamped(),  # a clamped seam
        lambda: shapes.box(size=(1e-9, 1e3, 1e3)),  # a thin plate
    ],
    ids=["disc", "needle", "thin-torus", "far-ball", "far-shell", "small-clamped-cylinder", "plate"],
)
def test_scaled_closed_solids_have_closed_outward_boundaries(make):
    s = make()
    m = s.mesh()
    quads, tris = m.boundary_faces()
    assert _closed_and_oriented(quads, tris) and m.is_closed()
    for f in list(quads) + list(tris):
        assert len(set(f)) == len(f)
    vol = _enclosed_volume_about(m.points, quads, tris)
    assert vol > 0
    assert abs(vol - s.volume()) < 0.05 * s.volume()
    v = m.cell_volumes()
    assert abs(v.sum() - s.volume()) < 0.05 * s.volume()


@pytest.mark.parametrize(
    "make",
    [shapes.cylinder, shapes.torus, shapes.sphere, lambda: shapes.sphere(inner_radius=0.4), lambda: shapes.cylinder(inner_radius=0),
     lambda: shapes.cylinder().clamped(), lambda: shapes.torus().clamped(), lambda: shapes.helix(tolerance=1e-2)],
    ids=["hollow-cylinder", "torus", "ball", "shell", "solid-cylinder", "clamped-cylinder", "clamped-torus", "helix"],
)
def test_closed_solids_boundary_is_consistently_oriented(make):
    m = make().mesh()
    quads, tris = m.boundary_faces()
    assert _closed_and_oriented(quads, tris)
    assert m.is_closed() and m.boundary_mesh().is_closed()
    assert _enclosed_volume_about(m.points, quads, tris) > 0


def test_clamped_seams_are_glued_like_closed_directions():
    for closed in (shapes.cylinder(), shapes.torus()):
        a, b = closed.mesh(), closed.clamped().mesh()
        assert len(b.points) == len(a.points)
        assert len(b.boundary_faces()[0]) == len(a.boundary_faces()[0])
        assert len(b.boundary_faces()[1]) == len(a.boundary_faces()[1])


@given(
    st.lists(st.floats(-8, 8), min_size=3, max_size=3),
    st.lists(st.floats(-2, 2), min_size=3, max_size=3),
    st.lists(st.integers(2, 4), min_size=3, max_size=3),
)
@example([8.0, -8.0, 0.0], [0.0, 0.0, 0.0], [2, 2, 2])
@example([-8.0, 3.0, 8.0], [1.5, -2.0, 0.5], [3, 2, 4])
def test_scaled_boxes_keep_their_boundary(log_size, offset, pp):
    size = [10.0**e for e in log_size]
    origin = [o * s for o, s in zip(offset, size)]
    m = shapes.box(size=size, origin=origin).mesh(plot_points=pp)
    a, b, c = (k - 1 for k in pp)
    assert len(m.points) == pp[0] * pp[1] * pp[2]
    quads, tris = m.boundary_faces()
    assert len(tris) == 0 and len(quads) == 2 * (a * b + b * c + a * c)
    assert _closed_and_oriented(quads, tris)
    np.testing.assert_allclose(_enclosed_volume_about(m.points, quads, tris), np.prod(size), rtol=1e-8)


@given(st.lists(st.floats(-8, 8), min_size=2, max_size=2), st.lists(st.integers(2, 4), min_size=2, max_size=2))
@example([8.0, -8.0], [2, 2])
@example([-8.0, 6.0], [3, 2])
def test_scaled_grids_keep_their_points(log_size, pp):
    # make_mesh and make_polyhedrons weld by the same rule
    size = [10.0**e for e in log_size]
    g2 = np.stack(np.meshgrid(np.linspace(0, size[0], pp[0]), np.linspace(0, size[1], pp[1]), indexing="ij"), axis=-1)
    q = bsolid.make_mesh(g2)
    assert len(q.points) == pp[0] * pp[1]
    assert len(q.boundary()) == 2 * (pp[0] - 1 + pp[1] - 1)
    g3 = np.stack(np.meshgrid(np.linspace(0, size[0], pp[0]), np.linspace(0, size[1], pp[1]), [0.0, 1.0], indexing="ij"), axis=-1)
    h = bsolid.make_polyhedrons(g3)
    assert len(h.points) == 2 * pp[0] * pp[1] and h.is_closed()


def test_slender_surface_keeps_its_points():
    surf = bsolid.BSplineSurface([[[0, 0, 0], [0, 1e-5, 0]], [[1e6, 0, 0], [1e6, 1e-5, 0]]])
    m = surf.mesh()
    assert len(m.points) == 4 and len(m.boundary()) == 4 and not m.is_closed()


def test_collapsed_surface_edge_is_welded_and_seam_glued():
    # a disc as (r, theta), clamped in theta: the centre collapses and the seam is glued
    ring = shapes.cylinder(inner_radius=0).clamped().boundary()[4]  # the w0 face: a clamped disc
    m = ring.mesh()
    n = m.node_to_point.shape  # the sample grid
    assert len(m.points) == (n[0] - 1) * (n[1] - 1) + 1  # the centre once, the seam once
    assert len(m.boundary()) == n[1] - 1  # only the rim


def test_triangle_mesh():
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    T = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])  # a tetrahedron, outward
    with pytest.raises(ValueError, match=r"cells of a QuadMesh must have shape \(M, 4\), got shape \(4, 3\); for triangles use TriangleMesh\(points, triangles\)"):
        bsolid.QuadMesh(V, T)
    q = bsolid.TriangleMesh(V, T)
    assert repr(q) == "TriangleMesh(4 points, 4 triangles)"
    assert not q.points.flags.writeable and not q.cells.flags.writeable
    with pytest.raises(AttributeError):
        q.points = V
    assert q.volume() == pytest.approx(1 / 6, rel=1e-15)
    np.testing.assert_array_equal(q.triangles(), T)
    assert len(q.boundary()) == 0 and q.is_closed()
    open_ = bsolid.TriangleMesh(V, T[:3])
    assert len(open_.boundary()) == 3 and not open_.is_closed()
    with pytest.raises(ValueError, match="needs a closed surface"):
        open_.volume()
    from bsolid import plot

    faces, _, _ = plot.Scene().add(q)._primitives()
    assert faces[0][0].shape == (4, 3, 3)
    faces, _, _ = plot.Scene().add(q, edgecolor="black")._primitives()
    assert faces[0][0].shape == (4, 3, 3)
    b = shapes.torus().mesh().boundary_mesh()
    assert isinstance(b, bsolid.TriangleMesh) and b.cells.shape[1] == 3 and b.is_closed()
    assert 0.95 * shapes.torus().volume() < b.volume() < shapes.torus().volume()  # the inscribed polyhedron of the samples


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: bsolid.QuadMesh(np.zeros((3, 3)), np.array([[0, 1, 2, 0, 1]])), r"cells of a QuadMesh must have shape \(M, 4\), got shape \(1, 5\)"),
        (lambda: bsolid.TriangleMesh(np.zeros((3, 3)), np.array([[0, 1, 2, 0]])), r"cells of a TriangleMesh must have shape \(M, 3\), got shape \(1, 4\)"),
        (lambda: bsolid.TriangleMesh(np.zeros((3, 3)), np.array([[0, 1, 3]])), r"cells must index the 3 points, got 3 at \[0, 2\]"),
        (lambda: bsolid.TriangleMesh(np.zeros((3, 3)), np.array([[0, -1, 2]])), r"cells must index the 3 points, got -1 at \[0, 1\]"),
        (lambda: bsolid.TriangleMesh(np.zeros((3, 3)), np.array([[0.0, 1, 2]])), r"cells must hold integers"),
        (lambda: bsolid.HexMesh(np.zeros((8, 3)), np.zeros((1, 7), int)), r"cells of a HexMesh must have shape \(M, 8\), got shape \(1, 7\)"),
        (lambda: bsolid.HexMesh(np.zeros((8, 2)), np.zeros((1, 8), int)), r"points of a HexMesh must have shape \(N, 3\), got shape \(8, 2\)"),
        (lambda: bsolid.TriangleMesh(np.full((3, 3), np.nan), np.array([[0, 1, 2]])), r"points must be finite"),
        (lambda: bsolid.make_polyhedrons(np.zeros((2, 2, 2, 3)), tol=-1.0), r"tol must be finite and at least 0, got -1"),
        (lambda: bsolid.make_mesh(np.zeros((2, 2, 3)), tol=float("nan")), r"tol must be finite and at least 0, got (nan|NaN)"),
    ],
)
def test_bad_mesh_input(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_hex_mesh_from_arrays_finds_its_boundary():
    g = np.stack(np.meshgrid(np.arange(3.0), np.arange(4.0), np.arange(2.0), indexing="ij"), axis=-1)
    h = bsolid.make_polyhedrons(g)
    user = bsolid.HexMesh(h.points, h.cells)
    assert sorted(map(tuple, np.sort(user.boundary(), axis=1))) == sorted(map(tuple, np.sort(h.boundary(), axis=1)))
    assert user.is_closed() and user.is_oriented()
    assert not h.points.flags.writeable and not user.cells.flags.writeable
