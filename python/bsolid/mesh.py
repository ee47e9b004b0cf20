"""Meshes: the paper's ``MakeMesh`` and ``MakePolyhedrons``, and the meshes of splines.

Points are shared between cells (not repeated eight times as in the paper's
``MakePolyhedrons``) and hexahedra follow VTK's vertex order. Points are
merged only where the solid is continuous: a closed direction's seam, a
collapsed line (a solid cylinder's axis, a torus's centre circle, a ball's
poles), and a seam where two boundary faces coincide with the solid on both
sides (a clamped full turn). Faces that coincide with the solid on the same
side (a solid folded onto itself) are kept, and the tolerance is relative to
each direction's extent, so slender solids keep their points. The boundary of
a closed solid is closed and oriented outward (``is_closed()``).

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

import types

import numpy as np

from . import _core
from ._convert import as_bool, as_float_array, per_direction
from ._extras import require

__all__ = ["QuadMesh", "TriangleMesh", "HexMesh", "make_mesh", "make_polyhedrons", "HEX_FACES"]

#: The six faces of a VTK hexahedron as vertex positions, each counter-clockwise
#: seen from outside a cell of positive volume (bottom, top, then the sides).
HEX_FACES = np.array(_core.HEX_FACES)


def _edges(faces):
    """The edges of polygons (K, n) in their order, collapsed ones (a == b) dropped: (E, 2)."""
    faces = np.asarray(faces)
    if faces.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    k = faces.shape[1]
    e = np.concatenate([faces[:, [i, (i + 1) % k]] for i in range(k)])
    return e[e[:, 0] != e[:, 1]]


def _is_closed(faces) -> bool:
    """Every edge of the polygons shared by exactly two of them (and at least one polygon)."""
    e = _edges(faces)
    if len(e) == 0:
        return False
    _, counts = np.unique(np.sort(e, axis=1), axis=0, return_counts=True)
    return bool((counts == 2).all())


def _is_oriented(faces) -> bool:
    """Closed, and every edge traversed once in each direction (outward or inward throughout)."""
    if not _is_closed(faces):
        return False
    e = _edges(faces)
    directed = np.unique(e, axis=0)
    return len(directed) == len(e)


def _checked(points, cells, point_data, kind, widths, dim=None):
    """The public constructor's rules: float points (N, dim), finite; integer
    cells (M, k) with k in ``widths``, each indexing a point; point data with one
    row per point. Returns copies (a mesh is immutable)."""
    pts = np.array(as_float_array(points, "points"), dtype=np.float64)
    if pts.ndim != 2 or (dim is not None and pts.shape[1] != dim) or pts.shape[1] < 1:
        want = f"(N, {dim})" if dim is not None else "(N, dim)"
        raise ValueError(f"points of a {kind} must have shape {want}, got shape {pts.shape}")
    if not np.isfinite(pts).all():
        i = int(np.argwhere(~np.isfinite(pts))[0][0])
        raise ValueError(f"points must be finite, got {pts[i].tolist()} at [{i}]")
    c = np.asarray(cells)
    if c.dtype.kind not in "iu" and not (c.size == 0 and c.dtype.kind == "f"):
        raise ValueError(f"cells must hold integers, got an array of dtype {c.dtype}")
    if c.ndim != 2 or c.shape[1] not in widths:
        want = " or ".join(f"(M, {w})" for w in widths)
        hint = "; for triangles use TriangleMesh(points, triangles)" if kind == "QuadMesh" and c.ndim == 2 and c.shape[1] == 3 else ""
        raise ValueError(f"cells of a {kind} must have shape {want}, got shape {c.shape}{hint}")
    c = np.array(c, dtype=np.int64)
    bad = (c < 0) | (c >= len(pts))
    if bad.any():
        i, j = (int(x) for x in np.argwhere(bad)[0])
        raise ValueError(f"cells must index the {len(pts)} points, got {int(c[i, j])} at [{i}, {j}]")
    data = {}
    for k, v in dict(point_data or {}).items():
        a = np.array(v)
        if a.ndim == 0 or len(a) != len(pts):
            raise ValueError(f"point_data[{k!r}] must have one row per point ({len(pts)}), got shape {a.shape}")
        data[k] = a
    return pts, c, data


class _Mesh:
    __slots__ = ("points", "cells", "point_data", "node_to_point", "_boundary")

    def _set(self, points, cells, point_data, node_to_point, boundary):
        data = dict(point_data or {})
        for a in (points, cells, node_to_point, *data.values()):
            if a is not None:
                a.setflags(write=False)
        put = object.__setattr__
        put(self, "points", points)
        put(self, "cells", cells)
        put(self, "point_data", types.MappingProxyType(data))
        put(self, "node_to_point", node_to_point)
        put(self, "_boundary", boundary)

    def __setattr__(self, name, value):
        raise AttributeError(f"{type(self).__name__} is immutable; build a new mesh from its arrays")

    __delattr__ = __setattr__

    @classmethod
    def _make(cls, points, cells, point_data=None, node_to_point=None, boundary=None):
        """A mesh from arrays the core made (no checks, no copies)."""
        self = object.__new__(cls)
        self._set(points, cells, point_data, node_to_point, boundary)
        return self

    def _repr_mimebundle_(self, include=None, exclude=None):
        """In a notebook: an interactive 3-D view (extra ``bsolid[jupyter]``),
        and the still picture (PNG) where scripts do not run."""
        from .viewer.notebook import mimebundle

        return mimebundle(self, include, exclude)

    def __len__(self):
        return len(self.cells)


class _SurfaceMesh(_Mesh):
    """What quad and triangle meshes share: boundary edges, closedness, export."""

    __slots__ = ()

    def boundary(self) -> np.ndarray:
        """The boundary edges (K, 2): edges used by exactly one face."""
        edges = _edges(self.cells)
        if len(edges) == 0:
            return edges
        key = np.sort(edges, axis=1)
        _, inv, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
        return edges[counts[inv.ravel()] == 1]

    def is_closed(self) -> bool:
        """Whether the surface is closed: every edge shared by exactly two faces
        (collapsed faces not counted); False for an empty mesh."""
        return _is_closed(self.triangles())

    def is_oriented(self) -> bool:
        """Whether the surface is closed and consistently oriented: every edge
        traversed once in each direction."""
        return _is_oriented(self.triangles())

    def to_meshio(self):
        """A ``meshio.Mesh`` (quads or triangles, with point data); needs meshio."""
        meshio = require("meshio", "io", "to_meshio()")

        pts = self.points if self.points.shape[1] == 3 else np.column_stack([self.points, np.zeros(len(self.points))])
        kind = "triangle" if self.cells.shape[1] == 3 else "quad"
        return meshio.Mesh(pts, [(kind, np.asarray(self.cells))], point_data=dict(self.point_data))

    def to_pyvista(self):
        """A ``pyvista.PolyData``; needs pyvista (extra ``bsolid[vtk]``)."""
        pv = require("pyvista", "vtk", "to_pyvista()")

        pts = self.points if self.points.shape[1] == 3 else np.column_stack([self.points, np.zeros(len(self.points))])
        faces = np.column_stack([np.full(len(self.cells), self.cells.shape[1]), self.cells]).ravel()
        mesh = pv.PolyData(pts, faces)
        for k, v in self.point_data.items():
            mesh.point_data[k] = v
        return mesh


class QuadMesh(_SurfaceMesh):
    """A surface mesh of quads: ``points`` (N, dim) and ``cells`` (M, 4),
    counter-clockwise in (u, v); a collapsed quad repeats a point index.
    ``point_data`` holds the parameters ``"uv"`` of a spline's mesh. A mesh of
    triangles is a :class:`TriangleMesh`.

    Parameters
    ----------
    points : array (N, dim)
        Finite coordinates.
    cells : integer array (M, 4)
        Point indices of each quad.
    point_data : dict, optional
        Arrays with one row per point.

    Raises
    ------
    ValueError
        Cells of another width (three columns: the message points to
        :class:`TriangleMesh`), indices outside the points, non-finite points.

    Examples
    --------
    >>> import numpy as np, bsolid
    >>> g = np.stack(np.meshgrid(np.arange(3.0), np.arange(2.0), indexing="ij"), axis=-1)
    >>> bsolid.QuadMesh(g.reshape(-1, 2), [[0, 2, 3, 1], [2, 4, 5, 3]])
    QuadMesh(6 points, 2 quads)
    """

    __slots__ = ()

    def __init__(self, points, cells, point_data=None):
        pts, c, data = _checked(points, cells, point_data, "QuadMesh", (4,))
        self._set(pts, c, data, None, None)

    def __repr__(self):
        kind = "triangles" if self.cells.shape[1] == 3 else "quads"
        return f"QuadMesh({len(self.points)} points, {len(self.cells)} {kind})"

    def triangles(self) -> np.ndarray:
        """The faces as triangles (quads split along their 0-2 diagonal), collapsed ones dropped: (K, 3)."""
        c = self.cells
        tris = c if c.shape[1] == 3 else np.concatenate([c[:, [0, 1, 2]], c[:, [0, 2, 3]]])
        ok = (tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 0] != tris[:, 2])
        return tris[ok]



class TriangleMesh(_SurfaceMesh):
    """A surface mesh of triangles: ``points`` (N, dim) and ``cells`` (M, 3),
    the triangles in the order and with the vertex order given (nothing is
    merged or reordered, so a deformed copy keeps the topology). A value like
    :class:`QuadMesh`: the arrays are read-only.

    Parameters
    ----------
    points : array (N, dim)
        Finite coordinates.
    triangles : integer array (M, 3)
        Point indices of each triangle.
    point_data : dict, optional
        Arrays with one row per point.

    Raises
    ------
    ValueError
        Cells not of three columns, indices outside the points, non-finite points.

    Examples
    --------
    >>> import numpy as np, bsolid
    >>> V = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]
    >>> tet = bsolid.TriangleMesh(V, [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])   # outward
    >>> tet, tet.is_closed(), round(tet.volume(), 12)
    (TriangleMesh(4 points, 4 triangles), True, 0.166666666667)
    """

    __slots__ = ()

    def __init__(self, points, triangles, point_data=None):
        pts, c, data = _checked(points, triangles, point_data, "TriangleMesh", (3,))
        self._set(pts, c, data, None, None)

    def __repr__(self):
        return f"TriangleMesh({len(self.points)} points, {len(self.cells)} triangles)"

    def triangles(self) -> np.ndarray:
        """The triangles, collapsed ones (a repeated index) dropped: (K, 3)."""
        c = self.cells
        ok = (c[:, 0] != c[:, 1]) & (c[:, 1] != c[:, 2]) & (c[:, 0] != c[:, 2])
        return c if ok.all() else c[ok]

    def volume(self) -> float:
        """The volume enclosed by a closed surface in 3-D: the sum of the signed
        tetrahedra (origin, a, b, c) / 6 (the divergence theorem), positive
        for outward triangles. A ValueError for an open surface or points not in 3-D."""
        if self.points.shape[1] != 3:
            raise ValueError(f"volume() needs points in 3-D, got {self.points.shape[1]} coordinates")
        if not self.is_closed():
            raise ValueError(f"volume() needs a closed surface, and {len(self.boundary())} edges of this one are used by one triangle only")
        t = self.triangles()
        # about the centroid of the points: the same sum, less cancellation far from the origin
        p = self.points - self.points.mean(axis=0)
        a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
        return float(np.einsum("ij,ij->", a, np.cross(b, c)) / 6.0)

    def to_trimesh(self):
        """A ``trimesh.Trimesh`` of the same vertices and faces (``process=False``:
        nothing merged or reordered); needs trimesh."""
        trimesh = require("trimesh", "io", "to_trimesh()")

        return trimesh.Trimesh(vertices=np.array(self.points), faces=np.array(self.cells), process=False)


def _hex_boundary(cells):
    """The faces of hexahedra (VTK order) used by exactly one cell, collapsed
    vertices removed: (quads, triangles), outward for cells of positive volume
    (the core's rule, ``hex_cells_boundary``)."""
    quads, tris = _core.hex_cells_boundary(np.asarray(cells).tolist())
    return np.array(quads, dtype=np.int64).reshape(-1, 4), np.array(tris, dtype=np.int64).reshape(-1, 3)


class HexMesh(_Mesh):
    """A hexahedral mesh: ``points`` (N, 3), ``cells`` (M, 8) in VTK vertex
    order; cells touching a collapsed face repeat point indices. ``point_data``
    holds the parameters ``"uvw"`` and ``"det_J"`` of a spline's mesh.

    A mesh made by ``mesh()`` or ``make_polyhedrons`` knows its boundary (the
    parameter box's faces, with seams glued); one built from arrays takes the
    cell faces used once.
    """

    __slots__ = ()

    def __init__(self, points, cells, point_data=None):
        pts, c, data = _checked(points, cells, point_data, "HexMesh", (8,), dim=3)
        self._set(pts, c, data, None, _hex_boundary(c))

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

    def is_closed(self) -> bool:
        """Whether the boundary is a closed surface: every edge shared by exactly
        two boundary faces (False for an empty boundary). The boundary of a
        solid is closed; an exporter can warn when this says otherwise."""
        return _is_closed(self.boundary(triangles=True))

    def is_oriented(self) -> bool:
        """Whether the boundary is closed and consistently oriented (every edge
        traversed once in each direction)."""
        return _is_oriented(self.boundary(triangles=True))

    def cell_volumes(self) -> np.ndarray:
        """The volume of each hexahedron of straight edges: five tetrahedra per cell
        (degenerate cells count what they still enclose)."""
        p = self.points[self.cells]  # (M, 8, 3)
        tets = [(0, 1, 3, 4), (1, 2, 3, 6), (1, 3, 4, 6), (3, 4, 6, 7), (1, 4, 5, 6)]
        vol = np.zeros(len(self.cells))
        for a, b, c, d in tets:
            vol += np.einsum("ij,ij->i", p[:, b] - p[:, a], np.cross(p[:, c] - p[:, a], p[:, d] - p[:, a])) / 6
        return vol

    def boundary_mesh(self) -> TriangleMesh:
        """The boundary as a :class:`TriangleMesh` (cells (K, 3)), with the point data."""
        return TriangleMesh._make(self.points, np.ascontiguousarray(self.boundary(triangles=True)), self.point_data)

    def to_meshio(self):
        """A ``meshio.Mesh`` of hexahedra with the point data; needs meshio."""
        meshio = require("meshio", "io", "to_meshio()")

        return meshio.Mesh(self.points, [("hexahedron", np.asarray(self.cells))], point_data=dict(self.point_data))

    def to_pyvista(self):
        """A ``pyvista.UnstructuredGrid``; needs pyvista (extra ``bsolid[vtk]``)."""
        pv = require("pyvista", "vtk", "to_pyvista()")

        cells = np.column_stack([np.full(len(self.cells), 8), self.cells]).ravel()
        grid = pv.UnstructuredGrid(cells, np.full(len(self.cells), 12, dtype=np.uint8), self.points)
        for k, v in self.point_data.items():
            grid.point_data[k] = v
        return grid


def _from_dict(d, point_data):
    cells = d["cells"]
    if cells.shape[1] == 8:
        return HexMesh._make(d["points"], cells, point_data, d["node_to_point"], (d["boundary_quads"], d["boundary_tris"]))
    return QuadMesh._make(d["points"], cells, point_data, d["node_to_point"])


def _grid_mesh(grid, axes, closed, tol, name):
    g = as_float_array(grid, "grid")
    cl = per_direction(closed, axes, "closed", scalar=as_bool)
    if tol is not None:
        t = as_float_array(tol, "tol")
        if t.ndim != 0:
            raise ValueError(f"tol must be one number, got shape {t.shape}")
        tol = float(t)
    return _from_dict(_core.mesh_from_grid(name, axes, g, cl, tol), {})


def make_mesh(grid, closed=False, tol=None) -> QuadMesh:
    """The paper's ``MakeMesh``: a grid of points (m, n, dim) as a quad mesh.

    ``closed`` (per axis or for both) merges the last row with the first.
    Boundary points are welded where a boundary edge collapses or two boundary
    edges coincide with the surface continuing across them, within ``tol`` per
    coordinate (default: relative to each direction's extent; see
    docs/limits.md, "Meshing")."""
    return _grid_mesh(grid, 2, closed, tol, "make_mesh")


def make_polyhedrons(grid, closed=False, tol=None) -> HexMesh:
    """The paper's ``MakePolyhedrons``: a grid (l, m, n, 3) as a hexahedral mesh
    with shared points, VTK vertex order, each cell's six faces (``faces()``)
    and the outer boundary (``boundary()``).

    ``closed`` merges the last layer of an axis with the first. Boundary points
    are welded where a boundary line collapses or two boundary faces coincide
    with the solid on both sides of them (never where they coincide with the
    solid on the same side), within ``tol`` per coordinate (default: relative
    to each direction's extent; see docs/limits.md, "Meshing")."""
    return _grid_mesh(grid, 3, closed, tol, "make_polyhedrons")
