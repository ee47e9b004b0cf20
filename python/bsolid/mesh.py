"""Meshes: the paper's ``MakeMesh`` and ``MakePolyhedrons``, and the meshes of splines.

Points are shared between cells (not repeated eight times as in the paper's
``MakePolyhedrons``), hexahedra follow VTK's vertex order, a closed direction
merges its seam and collapsed faces (a solid cylinder's axis, a ball's poles)
are welded, so the boundary of a closed solid is watertight.

>>> import numpy as np, bsolid
>>> g = np.stack(np.meshgrid(*[np.linspace(0, 1, 3)] * 3, indexing="ij"), axis=-1)
>>> m = bsolid.make_polyhedrons(g)
>>> m
HexMesh(27 points, 8 hexahedra)
>>> m.boundary().shape
(24, 4)
>>> bsolid.make_mesh(g[:, :, 0])
QuadMesh(9 points, 4 quads)
"""

from __future__ import annotations

import numpy as np

from . import _core
from ._convert import as_bool, as_float_array, per_direction

__all__ = ["QuadMesh", "HexMesh", "make_mesh", "make_polyhedrons", "HEX_FACES"]

#: The six faces of a VTK hexahedron as vertex positions, each counter-clockwise
#: seen from outside a cell of positive volume (bottom, top, then the sides).
HEX_FACES = np.array([[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]])


class _Mesh:
    __slots__ = ("points", "cells", "point_data", "node_to_point", "_boundary")

    def __init__(self, points, cells, point_data=None, node_to_point=None, boundary=None):
        self.points = points
        self.cells = cells
        self.point_data = dict(point_data or {})
        self.node_to_point = node_to_point
        self._boundary = boundary
        for a in (points, cells, node_to_point):
            if a is not None:
                a.setflags(write=False)

    def __len__(self):
        return len(self.cells)


class QuadMesh(_Mesh):
    """A quad mesh: ``points`` (N, dim), ``cells`` (M, 4) counter-clockwise in
    (u, v); a collapsed quad repeats a point index. ``point_data`` holds the
    parameters ``"uv"`` of a spline's mesh."""

    __slots__ = ()

    def __repr__(self):
        return f"QuadMesh({len(self.points)} points, {len(self.cells)} quads)"

    def triangles(self) -> np.ndarray:
        """The quads split into triangles, collapsed ones dropped: (K, 3)."""
        c = self.cells
        tris = np.concatenate([c[:, [0, 1, 2]], c[:, [0, 2, 3]]])
        ok = (tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 0] != tris[:, 2])
        return tris[ok]

    def boundary(self) -> np.ndarray:
        """The boundary edges (K, 2): edges used by exactly one quad."""
        c = self.cells
        edges = np.concatenate([c[:, [0, 1]], c[:, [1, 2]], c[:, [2, 3]], c[:, [3, 0]]])
        edges = edges[edges[:, 0] != edges[:, 1]]
        key = np.sort(edges, axis=1)
        _, inv, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
        return edges[counts[inv.ravel()] == 1]

    def to_meshio(self):
        """A ``meshio.Mesh`` (quads, with point data); needs meshio."""
        import meshio

        pts = self.points if self.points.shape[1] == 3 else np.column_stack([self.points, np.zeros(len(self.points))])
        return meshio.Mesh(pts, [("quad", np.asarray(self.cells))], point_data=self.point_data)

    def to_pyvista(self):
        """A ``pyvista.PolyData``; needs pyvista (extra ``bsolid[vtk]``)."""
        import pyvista as pv

        pts = self.points if self.points.shape[1] == 3 else np.column_stack([self.points, np.zeros(len(self.points))])
        faces = np.column_stack([np.full(len(self.cells), 4), self.cells]).ravel()
        mesh = pv.PolyData(pts, faces)
        for k, v in self.point_data.items():
            mesh.point_data[k] = v
        return mesh


class HexMesh(_Mesh):
    """A hexahedral mesh: ``points`` (N, 3), ``cells`` (M, 8) in VTK vertex
    order; cells touching a collapsed face repeat point indices. ``point_data``
    holds the parameters ``"uvw"`` and ``"det_J"`` of a spline's mesh."""

    __slots__ = ()

    def __repr__(self):
        return f"HexMesh({len(self.points)} points, {len(self.cells)} hexahedra)"

    def faces(self) -> np.ndarray:
        """Each cell's six quad faces, (M, 6, 4) point indices (order of ``HEX_FACES``)."""
        return self.cells[:, HEX_FACES]

    def boundary(self, triangles=False) -> np.ndarray:
        """The outer faces, oriented outward: quads (K, 4) where they are quads,
        and with ``triangles=True`` everything as triangles (K, 3). Faces on a
        collapsed axis or pole are triangles or dropped, never degenerate."""
        quads, tris = self._boundary
        if not triangles:
            if len(tris):
                raise ValueError(
                    f"the boundary has {len(tris)} triangles (next to a collapsed face); use boundary(triangles=True)"
                )
            return quads
        return np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]], tris]) if len(quads) else tris

    def boundary_faces(self):
        """The outer faces as ``(quads, triangles)``, both oriented outward."""
        return self._boundary

    def cell_volumes(self) -> np.ndarray:
        """The volume of each hexahedron of straight edges: six tetrahedra per cell
        (degenerate cells count what they still enclose)."""
        p = self.points[self.cells]  # (M, 8, 3)
        tets = [(0, 1, 3, 4), (1, 2, 3, 6), (1, 3, 4, 6), (3, 4, 6, 7), (1, 4, 5, 6), (0, 0, 0, 0)][:5]
        vol = np.zeros(len(self.cells))
        for a, b, c, d in tets:
            vol += np.einsum("ij,ij->i", p[:, b] - p[:, a], np.cross(p[:, c] - p[:, a], p[:, d] - p[:, a])) / 6
        return vol

    def boundary_mesh(self) -> QuadMesh:
        """The boundary as a surface mesh of triangles (as quads with a repeated last vertex)."""
        t = self.boundary(triangles=True)
        return QuadMesh(self.points, np.column_stack([t, t[:, 2]]), self.point_data)

    def to_meshio(self):
        """A ``meshio.Mesh`` of hexahedra with the point data; needs meshio."""
        import meshio

        return meshio.Mesh(self.points, [("hexahedron", np.asarray(self.cells))], point_data=self.point_data)

    def to_pyvista(self):
        """A ``pyvista.UnstructuredGrid``; needs pyvista (extra ``bsolid[vtk]``)."""
        import pyvista as pv

        cells = np.column_stack([np.full(len(self.cells), 8), self.cells]).ravel()
        grid = pv.UnstructuredGrid(cells, np.full(len(self.cells), 12, dtype=np.uint8), self.points)
        for k, v in self.point_data.items():
            grid.point_data[k] = v
        return grid


def _from_dict(d, point_data):
    cells = d["cells"]
    if cells.shape[1] == 8:
        return HexMesh(d["points"], cells, point_data, d["node_to_point"], (d["boundary_quads"], d["boundary_tris"]))
    return QuadMesh(d["points"], cells, point_data, d["node_to_point"])


def _grid_mesh(grid, axes, closed, tol, name):
    g = as_float_array(grid, "grid")
    if g.ndim != axes + 1:
        want = "(m, n, dim)" if axes == 2 else "(l, m, n, 3)"
        raise ValueError(f"grid for {name} must have shape {want}, got shape {g.shape}")
    if min(g.shape[:axes]) < 2:
        raise ValueError(f"grid for {name} needs at least 2 points along every axis, got shape {g.shape}")
    if not np.isfinite(g).all():
        raise ValueError(f"grid for {name} must be finite")
    cl = per_direction(closed, axes, "closed", scalar=as_bool)
    if tol is None:
        tol = 1e-10 * max(1.0, float(np.abs(g).max()))
    return _from_dict(_core.mesh_from_grid(g, cl, float(tol)), {})


def make_mesh(grid, closed=False, tol=None) -> QuadMesh:
    """The paper's ``MakeMesh``: a grid of points (m, n, dim) as a quad mesh.

    ``closed`` (per axis or for both) merges the last row with the first;
    boundary points closer than ``tol`` are welded."""
    return _grid_mesh(grid, 2, closed, tol, "make_mesh")


def make_polyhedrons(grid, closed=False, tol=None) -> HexMesh:
    """The paper's ``MakePolyhedrons``: a grid (l, m, n, 3) as a hexahedral mesh
    with shared points, VTK vertex order, each cell's six faces (``faces()``)
    and the outer boundary (``boundary()``)."""
    m = _grid_mesh(grid, 3, closed, tol, "make_polyhedrons")
    return m
