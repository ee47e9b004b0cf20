"""Meshes: counts and topology of known grids, positive cell volumes,
watertight boundaries of closed solids, exports read back by meshio."""

from collections import Counter

import numpy as np
import pytest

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
     lambda: shapes.sphere(inner_radius=0.4), lambda: shapes.cylinder().clamped(), lambda: shapes.helix(tolerance=1e-2)[0]],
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
        (lambda: bsolid.make_mesh(np.zeros((1, 3, 2))), ValueError, r"needs at least 2 points along every axis"),
        (lambda: bsolid.make_mesh(np.full((2, 2, 2), np.nan)), ValueError, r"must be finite"),
        (lambda: shapes.box().mesh(plot_points=(1, 2, 2)), ValueError, r"plot_points must be at least 2 per direction, got 1"),
        (lambda: shapes.box().mesh(plot_points=(2, 2)), ValueError, r"plot_points must be one value or one per direction \(3\), got 2 values"),
    ],
)
def test_bad_input(call, exc, match):
    with pytest.raises(exc, match=match):
        call()
