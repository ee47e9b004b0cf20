"""The boundary a picture shows: sampled on the faces (never a hex mesh),
exact outward normals, triangles wound about them, the face rules."""

import numpy as np
import pytest

import bsolid
from bsolid import _shell, paper, plot, shapes


def _sides(s):
    return [sh.side for sh in _shell.solid_shell(s)]


def test_which_faces_show():
    assert _sides(shapes.sphere(1.0)) == [(0, 1)]  # centre and poles collapse, w closed
    assert _sides(shapes.cylinder(2.0)) == [(0, 1), (2, 0), (2, 1)]  # the axis collapses
    assert _sides(shapes.cylinder(2.0, inner_radius=1.0)) == [(0, 0), (0, 1), (2, 0), (2, 1)]
    assert _sides(shapes.torus(2.0, 1.0)) == [(0, 1)]
    assert len(_sides(paper.first_example())) == 6  # folded onto itself: all six show
    # a clamped full turn (not closed): the two faces of the seam coincide with
    # the solid on both sides and do not show
    ring = paper.ring_solid()
    assert not any(ring.closed) and (1, 0) not in _sides(ring) and (1, 1) not in _sides(ring)


@pytest.mark.parametrize("make", [lambda: shapes.sphere(1.5), lambda: shapes.sphere(1.0, inner_radius=0.5)])
def test_normals_are_exact_and_outward(make):
    s = make()
    for sh in _shell.solid_shell(s):
        x = sh.points.reshape(-1, 3)
        n = sh.normals.reshape(-1, 3)
        r = np.linalg.norm(x, axis=1)
        outward = 1.0 if np.isclose(r.max(), 1.5) or r.mean() > 0.75 else -1.0
        # the exact normal of a sphere is x / |x|, poles included (the limit inside)
        assert np.max(np.abs(n - outward * x / r[:, None])) < 1e-9


@pytest.mark.parametrize("s", [shapes.torus(2.0, 1.0), shapes.box((1.0, 2.0, 3.0)), shapes.sphere(1.0), shapes.cylinder(2.0), shapes.helix(),
                               shapes.cylinder(2.0, inner_radius=1.0), paper.ring_solid()],
                         ids=["torus", "box", "sphere", "cylinder", "helix", "hollow", "ring"])
def test_triangles_wind_counter_clockwise_about_the_normals(s):
    # (the paper's first example folds its faces onto themselves, where no
    # orientation is consistent; it is drawn two-sided)
    for sh in _shell.solid_shell(s):
        x = sh.points.reshape(-1, 3)
        n = sh.normals.reshape(-1, 3)
        a, b, c = (x[sh.triangles[:, k]] for k in range(3))
        face = np.cross(b - a, c - a)
        assert np.all(np.einsum("ij,ij->i", face, n[sh.triangles].sum(axis=1)) > 0)


def test_a_box_normals_point_out():
    s = shapes.box((1.0, 2.0, 3.0))
    for sh in _shell.solid_shell(s):
        d, end = sh.side
        want = np.zeros(3)
        want[d] = 1.0 if end else -1.0
        assert np.allclose(sh.normals.reshape(-1, 3), want, atol=1e-15)


def test_pictures_of_solids_never_build_a_hex_mesh(monkeypatch, tmp_path):
    def refuse(*a, **k):
        raise AssertionError("a picture of a solid built its hex mesh")

    monkeypatch.setattr(bsolid.BSplineSolid, "mesh", refuse)
    monkeypatch.setattr(bsolid.BSplineSurface, "mesh", refuse)
    s = shapes.torus(2.0, 1.0)
    plot.Scene().add(s, plot_points=150).save(tmp_path / "t.png")
    sheets = _shell.solid_shell(s, plot_points=150)
    assert sum(len(sh.triangles) for sh in sheets) == 2 * 149 * 149  # the one face that shows


def test_a_surface_sheet_has_exact_normals():
    s = paper.ring_solid().iso(u=0.5)
    sh = _shell.surface_sheet(s)
    ru = s.evaluate_grid(*[sh.params[:, 0, 0], sh.params[0, :, 1]], deriv=(1, 0))
    rv = s.evaluate_grid(*[sh.params[:, 0, 0], sh.params[0, :, 1]], deriv=(0, 1))
    n = np.cross(ru, rv)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    assert np.max(np.abs(n - sh.normals)) < 1e-12
