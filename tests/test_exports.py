"""Meshes out: every export read back by an independent reader; the hex
cells' volumes add up to the solid's volume within the sampling error."""

import numpy as np
import pytest

from bsolid import io, paper, shapes

meshio = pytest.importorskip("meshio")


@pytest.mark.parametrize("ext", ["vtu", "vtk"])
def test_volume_mesh_export(tmp_path, ext):
    s = shapes.cylinder()
    path = tmp_path / f"c.{ext}"
    io.export_mesh(path, s, plot_points=(3, 65, 3))
    m = meshio.read(path)
    hexes = m.cells_dict["hexahedron"]
    assert len(hexes) == 2 * 64 * 2
    np.testing.assert_allclose(m.point_data["det_J"], s.mesh(plot_points=(3, 65, 3)).point_data["det_J"])
    assert m.point_data["uvw"].shape == (len(m.points), 3)
    # straight-edged cells of a sampled solid: their volumes add up to the volume within the sampling error
    p = m.points[hexes]
    vol = 0.0
    for a, b, c, d in [(0, 1, 3, 4), (1, 2, 3, 6), (1, 3, 4, 6), (3, 4, 6, 7), (1, 4, 5, 6)]:
        vol += np.einsum("ij,ij->i", p[:, b] - p[:, a], np.cross(p[:, c] - p[:, a], p[:, d] - p[:, a])).sum() / 6
    assert abs(vol - s.volume()) < 2e-3 * s.volume()


@pytest.mark.parametrize("ext", ["stl", "obj", "ply", "off"])
def test_boundary_exports(tmp_path, ext):
    s = shapes.torus()
    path = tmp_path / f"t.{ext}"
    io.export_mesh(path, s)
    m = meshio.read(path)
    tri = m.cells_dict["triangle"]
    ref = s.mesh()
    assert len(tri) == len(ref.boundary(triangles=True))
    # watertight: every edge twice
    e = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    if ext != "stl":  # STL stores each triangle's own vertices
        _, counts = np.unique(e, axis=0, return_counts=True)
        assert set(counts) == {2}
    p = m.points
    enclosed = np.einsum("ij,ij->i", p[tri[:, 0]], np.cross(p[tri[:, 1]], p[tri[:, 2]])).sum() / 6
    assert abs(enclosed - s.volume()) < 0.05 * s.volume()


def test_glb_with_colours(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    path = tmp_path / "h.glb"
    io.export_mesh(path, shapes.sphere(), color="red")
    scene = trimesh.load(path)
    mesh = list(scene.geometry.values())[0] if hasattr(scene, "geometry") else scene
    assert len(mesh.faces) == len(shapes.sphere().mesh().boundary(triangles=True))
    colours = mesh.visual.vertex_colors
    assert (colours[:, 0] == 255).all() and (colours[:, 1] == 0).all()


def test_bad_export(tmp_path):
    with pytest.raises(ValueError, match=r"path must end in \.vtu, \.vtk"):
        io.export_mesh(tmp_path / "x.dxf", shapes.box())
    with pytest.raises(TypeError, match="export_mesh needs a solid"):
        io.export_mesh(tmp_path / "x.stl", paper.curve_2d())


def test_an_open_solid_boundary_warns_and_the_cli_exits_1(tmp_path, monkeypatch):
    """A solid's boundary is closed; an export of one that is not (faces lost
    by the meshing) warns, and the CLI says so and exits 1."""
    import warnings

    import bsolid
    from bsolid import cli, io, shapes
    from bsolid.mesh import HexMesh

    s = shapes.box()
    m = s.mesh()
    # drop half the cells: the boundary of what is left is still closed, so
    # instead hand the exporter a mesh whose boundary lost a face
    real = HexMesh.boundary

    def lossy(self, triangles=False):
        return real(self, triangles)[2:]

    monkeypatch.setattr(HexMesh, "boundary", lossy)
    with pytest.warns(io.ExportWarning, match="not a closed surface"):
        io.export_mesh(tmp_path / "a.stl", m)
    path = tmp_path / "box.json"
    bsolid.save(path, s)
    assert cli.main(["export", str(path), "-o", str(tmp_path / "b.stl")]) == 1


def test_an_empty_export_is_refused(tmp_path):
    import bsolid
    from bsolid.mesh import QuadMesh

    empty = QuadMesh(np.zeros((0, 3)), np.zeros((0, 4), dtype=np.int64))
    with pytest.raises(ValueError, match="nothing to write"):
        bsolid.io.export_mesh(tmp_path / "e.stl", empty)
    assert not (tmp_path / "e.stl").exists()
