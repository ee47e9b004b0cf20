"""VTK Bézier cells: written by bsolid through VTK's writer, read back with
VTK's reader and evaluated by VTK's own cell functions (an independent
evaluator), against bsolid's evaluation."""

import re

import numpy as np
import pytest

import bsolid
from bsolid import iga, io, paper, shapes

vtk = pytest.importorskip("vtkmodules.vtkIOXML")
vtk_core = pytest.importorskip("vtkmodules.vtkCommonCore")


def read_back(path):
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(path))
    reader.Update()
    return reader.GetOutput()


CASES = {
    "hollow cylinder": lambda: shapes.cylinder(2.0, inner_radius=1.0),
    "torus": lambda: shapes.torus(),
    "ball": lambda: shapes.sphere(),
    "paper's NURBS solid": lambda: paper.nurbs_example(),
    "cubic solid, refined": lambda: paper.first_example().elevate_degree(u=1, v=1, w=1).refine(u=[0.3], w=[0.6, 0.7]),
    "anisotropic degrees": lambda: shapes.torus().elevate_degree(u=2, v=1),
    "surface": lambda: shapes.torus().boundary()[1],
    "planar surface": lambda: paper.ring_surface(),
    "curve": lambda: paper.curve_3d(),
    "rational curve": lambda: shapes.torus().edges()[4],
}


@pytest.mark.parametrize("min_degree", [1, 2])
@pytest.mark.parametrize("name", CASES)
def test_vtk_evaluates_the_cells_as_bsolid(tmp_path, name, min_degree):
    s = CASES[name]()
    path = tmp_path / "cells.vtu"
    iga.write_vtk_bezier(path, s, min_degree=min_degree)
    head = path.read_bytes()[:2000].decode("latin-1")
    version = float(re.search(r'<VTKFile type="UnstructuredGrid" version="([0-9.]+)"', head).group(1))
    if s._NDIR == 3:
        # below 2.1 VTK's reader applies the V8-to-V9 permutation of
        # higher-order hexahedra; quadrilaterals and curves have none, and VTK
        # writes them as version 0.1 (read back right, as the loop below shows)
        assert version >= 2.1
    assert 'RationalWeights="RationalWeights"' in head and 'HigherOrderDegrees="HigherOrderDegrees"' in head
    grid = read_back(path)
    ext = iga.extract(s)
    nd = s._NDIR
    assert grid.GetNumberOfCells() == ext.elements
    degrees = [max(p, min_degree) for p in ext.degree]
    assert grid.GetCell(0).GetNumberOfPoints() == np.prod(np.array(degrees) + 1)
    rng = np.random.default_rng(7)
    x = np.zeros(3)
    scale = np.abs(s.control_points).max()
    for e in range(ext.elements):
        cell = grid.GetCell(e)
        assert cell.GetCellType() == iga.VTK_BEZIER_CELL[nd]
        lo, hi = ext.bounds[e, :, 0], ext.bounds[e, :, 1]
        pc = rng.random((4, nd))
        want = s.evaluate(np.squeeze(lo + pc * (hi - lo), -1) if nd == 1 else lo + pc * (hi - lo))
        for k in range(len(pc)):
            pcoords = np.zeros(3)
            pcoords[:nd] = pc[k]
            weights = np.zeros(cell.GetNumberOfPoints())
            cell.EvaluateLocation(vtk_core.reference(0), pcoords, x, weights)
            np.testing.assert_allclose(x[: s.dim], want[k], rtol=0, atol=1e-12 * scale, err_msg=f"element {e}")
            if s.dim < 3:
                assert x[2] == 0.0


def test_export_mesh_bezier_and_the_command_line(tmp_path):
    s = shapes.torus()
    io.export_mesh(tmp_path / "a.vtu", s, cells="bezier")
    assert read_back(tmp_path / "a.vtu").GetNumberOfCells() == iga.extract(s).elements
    with pytest.raises(ValueError, match=r"cells='bezier' writes \.vtu only"):
        io.export_mesh(tmp_path / "a.vtk", s, cells="bezier")
    with pytest.raises(ValueError, match=r"cells must be 'linear' or 'bezier', got 'quadratic'"):
        io.export_mesh(tmp_path / "a.vtu", s, cells="quadratic")
    from bsolid import cli

    bsolid.save(tmp_path / "t.json", s)
    assert cli.main(["export", str(tmp_path / "t.json"), "-o", str(tmp_path / "b.vtu"), "--bezier"]) == 0
    assert read_back(tmp_path / "b.vtu").GetNumberOfCells() == iga.extract(s).elements
    assert cli.main(["export", str(tmp_path / "t.json"), "-o", str(tmp_path / "b.stl"), "--bezier"]) == 2
    assert not (tmp_path / "b.stl").exists()


def test_bad_input_writes_nothing(tmp_path, monkeypatch):
    p = tmp_path / "x.vtu"
    with pytest.raises(ValueError, match="path must end in .vtu for Bézier cells"):
        iga.write_vtk_bezier(tmp_path / "x.vtk", shapes.box())
    with pytest.raises(ValueError, match=r"degree must be at least 1 in every direction .* \(elevate_degree\(u=1\) first\)"):
        iga.write_vtk_bezier(p, bsolid.BSplineCurve([[0.0], [1.0]], degree=0))
    with pytest.raises(ValueError, match="min_degree must be an integer of at least 1, got 0"):
        iga.write_vtk_bezier(p, shapes.box(), min_degree=0)
    with pytest.raises(ValueError, match="VTU holds points of at most 3 coordinates, got 4"):
        iga.write_vtk_bezier(p, bsolid.BSplineCurve(np.eye(4)))
    old = bsolid.limits()["max_bytes"]
    try:
        bsolid.set_limits(max_bytes=4096)
        with pytest.raises(ValueError, match="^elements: the Bézier extraction would need"):
            iga.write_vtk_bezier(p, shapes.torus(), min_degree=1)
    finally:
        bsolid.set_limits(max_bytes=old)
    import builtins

    real = builtins.__import__

    def no_vtk(name, *a, **k):
        if name.split(".")[0] in ("vtk", "vtkmodules"):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_vtk)
    import importlib

    monkeypatch.setattr(importlib, "import_module", lambda name, *a: no_vtk(name))
    with pytest.raises(ModuleNotFoundError, match=r"cells='bezier' needs vtkmodules: pip install bsolid\[vtk\]"):
        iga.write_vtk_bezier(p, shapes.box())
    assert list(tmp_path.iterdir()) == []
