"""Pictures: produced, not blank, the expected colours where the solid is,
the same scene gives the same file, every format writes."""

import io
import os

import numpy as np
import pytest

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402

import bsolid  # noqa: E402
from bsolid import paper, plot, shapes  # noqa: E402


def _png(scene, tmp_path, name="x.png"):
    path = tmp_path / name
    scene.save(path)
    return mpimg.imread(path)[..., :3]


def test_a_solid_is_drawn_in_its_colour(tmp_path):
    img = _png(plot.Scene(view_point=(0, -0.6, 3), boxed=False).add(shapes.torus(), color="red", knot_lines=False), tmp_path)
    assert img.shape == (560, 720, 3)
    red = (img[..., 0] > 0.45) & (img[..., 1] < 0.2) & (img[..., 2] < 0.2)
    white = img.min(axis=-1) > 0.98
    assert 0.15 < red.mean() < 0.8, "the torus covers a good part of the image"
    assert white.mean() > 0.15, "with background around it"
    # the centre of the picture is the torus' hole: background
    h, w = red.shape
    assert white[h // 2 - 5:h // 2 + 5, w // 2 - 5:w // 2 + 5].mean() > 0.9
    # nothing is clipped: the border rows and columns are background
    assert white[0].all() and white[-1].all() and white[:, 0].all() and white[:, -1].all()


def test_lattice_colours_follow_the_papers_meshing(tmp_path):
    solid = paper.first_example()
    img = _png(plot.Scene(view_point=paper.VIEW_POINT, boxed=False).add(plot.Lattice(solid)), tmp_path)
    red = (img[..., 0] > 0.8) & (img[..., 1] < 0.3) & (img[..., 2] < 0.3)
    green = (img[..., 1] > 0.35) & (img[..., 0] < 0.3) & (img[..., 2] < 0.3)
    blue = (img[..., 2] > 0.8) & (img[..., 0] < 0.3) & (img[..., 1] < 0.3)
    assert red.sum() > 200 and green.sum() > 200 and blue.sum() > 200


def test_transparent_solid_shows_the_lattice_behind(tmp_path):
    solid = paper.first_example()
    scene = plot.Scene(view_point=paper.VIEW_POINT).add(plot.Lattice(solid)).add(solid, color="yellow", opacity=0.2)
    img = _png(scene, tmp_path)
    yellowish = (img[..., 0] > 0.7) & (img[..., 1] > 0.7) & (img[..., 2] < 0.6)
    assert yellowish.sum() > 2000


def test_same_scene_same_file(tmp_path):
    scene = plot.Scene().add(shapes.cylinder()).add(plot.Points([[0, 0, 0]]))
    for ext in ("png", "svg", "pdf"):
        a, b = tmp_path / f"a.{ext}", tmp_path / f"b.{ext}"
        scene.save(a)
        scene.save(b)
        assert a.read_bytes() == b.read_bytes(), ext
        assert a.stat().st_size > 1000


def test_planar_items_draw_in_2d(tmp_path):
    img = _png(plot.Scene(boxed=False).add(paper.curve_2d()), tmp_path)
    nonwhite = img.min(axis=-1) < 0.9
    assert nonwhite.mean() > 0.005


def test_basis_plots(tmp_path):
    fig = plot.plot_basis(2, paper.BASIS_KNOTS, 2)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    assert buf.tell() > 5000
    fig3 = plot.plot_tensor_basis(2, paper.BASIS_KNOTS, 2)
    assert type(fig3) is type(fig)  # the same kind of object: a matplotlib Figure
    fig3.savefig(tmp_path / "t.png")
    img = mpimg.imread(tmp_path / "t.png")[..., :3]
    assert (img.min(axis=-1) < 0.9).mean() > 0.1
    # several indices: one curve each, the values of bsolid.basis with an index array
    many = plot.plot_basis(2, paper.BASIS_KNOTS, range(5))
    lines = many.axes[0].get_lines()
    assert len(lines) == 5
    np.testing.assert_array_equal(np.array([ln.get_ydata() for ln in lines]), bsolid.basis(2, paper.BASIS_KNOTS, range(5), lines[0].get_xdata()))


def test_paper_figures_and_gallery(tmp_path):
    files = paper.figures(tmp_path)
    names = sorted(os.path.basename(f) for f in files)
    scenes = [n for n, _, _ in paper.FIGURES if not n.startswith("fig1")]  # Fig. 1 is a basis plot
    assert "index.html" in names and len(names) == len(paper.FIGURES) + len(scenes) + 1
    assert {f"{n}.html" for n in scenes} <= set(names)  # each scene's interactive view
    for n in ["fig1a.png", "fig4b.png", "fig5a.png", "fig6a.png", "fig7d.png", "fig8a.png", "fig9a.png"]:
        img = mpimg.imread(tmp_path / n)[..., :3]
        assert img.std() > 0.05, f"{n} is not blank"
    html = (tmp_path / "index.html").read_text()
    for name, caption, code in paper.FIGURES:
        assert f'src="{name}.png"' in html
    assert "make_polyhedrons" in html and "Fig. 9" in html
    assert all(f'href="{n}.html"' in html for n in scenes)


def test_hollow_cylinder_steps_end_exact():
    s = paper.hollow_cylinder_step(4)
    g = paper.sample(s, (5, 33, 3))
    # the ring net's axis 0 is the height, axis 2 runs from the outer to the inner wall
    np.testing.assert_allclose(np.hypot(g[..., 0, 0], g[..., 0, 1]), 2.0, atol=1e-14)
    np.testing.assert_allclose(np.hypot(g[..., -1, 0], g[..., -1, 1]), 1.0, atol=1e-14)
    ring = paper.sample(paper.hollow_cylinder_step(1), (5, 33, 3))
    assert np.abs(np.hypot(ring[..., 0, 0], ring[..., 0, 1]) - 2.0).max() > 0.05  # the paper's start is not round


@pytest.mark.parametrize(
    "call, exc, match",
    [
        (lambda: plot.Scene(view_point=(0, 0, 0)), ValueError, r"view_point must be 3 finite numbers, not all zero"),
        (lambda: plot.Scene().add(shapes.box(), colour="red"), TypeError, r"unknown style option"),
        (lambda: plot.Scene().add("torus").figure(), TypeError, r"cannot draw a str"),
        (lambda: plot.Scene().figure(), ValueError, r"the scene is empty"),
        (lambda: plot.Scene().add(shapes.box()).save("x.gif"), ValueError, r"path must end in .png, .svg, .pdf or .html"),
    ],
)
def test_bad_input(call, exc, match):
    with pytest.raises(exc, match=match):
        call()


def test_failed_save_leaves_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "keep.png"
    path.write_bytes(b"old")
    scene = plot.Scene().add(shapes.box())

    def boom(*a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(plot.Scene, "figure", boom)
    with pytest.raises(RuntimeError):
        scene.save(path)
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["keep.png"]
    monkeypatch.undo()
    plot.Scene().add(shapes.box()).save(path)
    assert path.read_bytes()[:4] == b"\x89PNG"
    assert (path.stat().st_mode & 0o777) == (0o666 & ~_umask())


def _umask():
    m = os.umask(0)
    os.umask(m)
    return m


def _vtk_can_render():
    try:
        import pyvista  # noqa: F401
    except ImportError:
        return False
    return bool(os.environ.get("DISPLAY"))


@pytest.mark.skipif(not _vtk_can_render(), reason="needs pyvista (extra bsolid[vtk]) and an X display (Xvfb)")
def test_pyvista_backend_draws_translucent_faces(tmp_path):
    path = tmp_path / "pv.png"
    plot.Scene(boxed=False).add(shapes.torus(), color="red", opacity=0.5).save(path, backend="pyvista")
    img = mpimg.imread(path)[..., :3]
    reddish = (img[..., 0] > 0.6) & (img[..., 1] < 0.6) & (img[..., 2] < 0.6)
    assert reddish.mean() > 0.05, "translucent faces are visible (depth peeling works)"


def test_a_solid_collapsed_to_a_point_draws_without_warnings(tmp_path):
    import warnings

    solid = bsolid.BSplineSolid(np.zeros((2, 2, 2, 3)) + [1.0, 2.0, 3.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        img = _png(plot.Scene().add(solid), tmp_path)
    assert img.shape == (560, 720, 3)


def test_pyvista_backend_names_its_extra_when_missing(tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "pyvista", None)  # import pyvista raises
    with pytest.raises(ModuleNotFoundError, match=r"pip install bsolid\[vtk\]"):
        plot.Scene().add(shapes.torus()).save(tmp_path / "pv.png", backend="pyvista")
    assert not (tmp_path / "pv.png").exists()


@pytest.mark.parametrize("make, message", [
    (lambda: plot.Scene(image_size=(10**6, 10**6)), "image_size: a picture of 1000000 x 1000000 pixels exceeds 32768"),
    (lambda: plot.Scene(image_size=(720, 560), dpi=float("nan")), "dpi must be a positive finite number"),
    (lambda: plot.Scene(image_size=(720, 560)).save("x.png", dpi=10**5), "dpi: a picture of 720000 x 560000 pixels"),
    (lambda: plot.plot_basis(2, [0, 0, 0, 1, 1, 1], 0, samples=10**12), "samples must be at most"),
])
def test_picture_sizes_are_checked_before_rendering(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def _field_faces(scene):
    bars = []
    faces, _, _ = scene._primitives(bars)
    return faces, bars


def test_a_field_colours_each_face_by_its_vertices_mean_value():
    import matplotlib as mpl

    # det J of a box is constant
    box = shapes.box((2.0, 1.0, 0.5))
    faces, bars = _field_faces(plot.Scene().add(box, field="det_J", colormap="plasma"))
    (label, lo, hi, cmap), = bars
    assert label == "det J" and cmap == "plasma"
    assert lo == pytest.approx(1.0, rel=1e-12) and hi == pytest.approx(1.0, rel=1e-12)
    # a callable of the points: each face the colour of its centroid's z (z is
    # linear on the flat faces, so the mean of the vertices is exact)
    faces, bars = _field_faces(plot.Scene().add(box, field=lambda p: p[:, 2], knot_lines=False))
    (label, lo, hi, cmap), = bars
    assert label == "field" and (lo, hi) == pytest.approx((0.0, 0.5))
    viridis = mpl.colormaps["viridis"]
    for F, c, _ in faces:
        assert c.shape == (len(F), 4)
        want = viridis((F[:, :, 2].mean(axis=1) - lo) / (hi - lo))
        assert np.allclose(c, want, atol=1e-12)
    # meshes: point data by name, an array, a callable; hex cells too
    m = paper.first_example().mesh(6)
    for field in ("det_J", m.point_data["det_J"], lambda p: np.linalg.norm(p, axis=1)):
        for cells in (False, True):
            faces, bars = _field_faces(plot.Scene().add(m, field=field, cells=cells))
            assert len(bars) == 1 and all(np.ndim(c) == 2 for F, c, _ in faces)
    faces, bars = _field_faces(plot.Scene().add(paper.random_surface(), field=lambda p: p[:, 2]))
    assert len(bars) == 1
    # without a field: one colour per group, no bar
    faces, bars = _field_faces(plot.Scene().add(box))
    assert bars == [] and all(np.ndim(c) == 1 for _, c, _ in faces)


def test_a_field_picture_has_its_colour_bar(tmp_path):
    s = paper.nurbs_example()
    plain = _png(plot.Scene().add(s), tmp_path, "plain.png")
    img = _png(plot.Scene().add(s, field="det_J"), tmp_path, "field.png")
    assert img.shape == plain.shape
    # the colour bar: a column right of the picture running through viridis
    # from dark purple (bottom) to yellow (top)
    h, w, _ = img.shape
    col = img[:, int(w * 0.9) - 20:w].reshape(-1, 3)
    purple = (col[:, 0] > 0.2) & (col[:, 0] < 0.35) & (col[:, 1] < 0.1) & (col[:, 2] > 0.3)
    yellow = (col[:, 0] > 0.9) & (col[:, 1] > 0.85) & (col[:, 2] < 0.25)
    assert purple.sum() > 50 and yellow.sum() > 50
    assert not ((plain.reshape(-1, 3)[:, 0] > 0.9) & (plain.reshape(-1, 3)[:, 1] > 0.85) & (plain.reshape(-1, 3)[:, 2] < 0.25)).sum() > 50
    # reproducible, and every format writes
    again = tmp_path / "again.png"
    plot.Scene().add(s, field="det_J").save(again)
    assert again.read_bytes() == (tmp_path / "field.png").read_bytes()
    for ext in ("svg", "pdf"):
        plot.Scene().add(s, field="det_J", plot_points=6).save(tmp_path / f"x.{ext}")


def test_bsolid_render_colours_a_picture_by_det_j(tmp_path):
    from bsolid.cli import main

    model = tmp_path / "torus.json"
    bsolid.save(model, shapes.torus())
    out = tmp_path / "torus.png"
    def gold(path):
        img = mpimg.imread(path)[..., :3]
        return ((img[..., 0] > 0.8) & (img[..., 1] > 0.6) & (img[..., 2] < 0.45) & (img[..., 2] > 0.2)).mean()

    assert main(["render", str(model), "-o", str(tmp_path / "plain.png")]) == 0
    assert gold(tmp_path / "plain.png") > 0.1  # the solid's own colour, without a field
    assert main(["render", str(model), "-o", str(out), "--field", "det_J"]) == 0
    assert gold(out) < 0.01  # coloured by the field instead
