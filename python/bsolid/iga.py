"""Isogeometric analysis: the spline's own basis as a finite-element basis.

A B-spline or NURBS curve, surface or solid is the geometry *and* the basis
of isogeometric analysis (Hughes, Cottrell & Bazilevs 2005). This module
gives what a solver needs, computed in the Rust core (docs/iga.md):

- ``basis_functions``
  (and the curve's and the surface's): the non-zero basis functions and
  their derivatives at a batch of parameters, with their control points'
  indices;
- :func:`extract`: the Bézier extraction of Borden, Scott, Evans & Hughes
  (2011), "Isogeometric finite element data structures based on Bézier
  extraction of NURBS": per direction the extraction operators ``C^e`` of
  every non-empty span, the elements, the IEN array and each element's
  Bézier control points and weights;
- :func:`element_quadrature`: a Gauss-Legendre rule per element, in
  reference coordinates and mapped, with ``det J``.

Elements, and the functions and Bézier points of an element, are in C order
(``u`` slowest), as the control net.

>>> import numpy as np, bsolid
>>> from bsolid import iga, shapes
>>> ext = iga.extract(shapes.cylinder(2.0, inner_radius=1.0))
>>> ext.elements, ext.ien.shape, ext.points.shape
(4, (4, 12), (4, 12, 3))
>>> rule = iga.element_quadrature(shapes.box())
>>> float(rule.weights.sum())
1.0
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ._convert import as_int, per_direction

__all__ = ["BezierExtraction", "ElementQuadrature", "derivative_orders", "extract", "element_quadrature", "write_vtk_bezier", "VTK_BEZIER_CELL"]


def _readonly(a):
    if a is not None:
        a.setflags(write=False)
    return a


def derivative_orders(ndir, deriv):
    """The derivative orders of ``basis_functions``
    with ``deriv > 0``: every multi-index of total order at most ``deriv``,
    by total order, then with the higher order in ``u`` first.

    Returns
    -------
    list of tuple
        One tuple of ``ndir`` orders per row of ``values``.

    >>> from bsolid import iga
    >>> iga.derivative_orders(3, 1)
    [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
    >>> iga.derivative_orders(1, 2)
    [(0,), (1,), (2,)]
    """
    from . import _core

    nd = as_int(ndir, "ndir")
    if nd not in (1, 2, 3):
        raise ValueError(f"ndir must be 1, 2 or 3, got {nd}")
    k = as_int(deriv, "deriv", minimum=0)
    # the core's order: ask a one-point spline of this many directions
    if k > _core.MAX_DERIV:
        raise ValueError(f"deriv must be an integer in [0, {_core.MAX_DERIV}], got {k}")
    pts = np.zeros((1,) * nd + (1,))
    s = _core.TensorSpline(nd, pts, None, [None] * nd, [None] * nd, [False] * nd)
    _, _, orders = s.basis_functions(np.zeros((1, nd)), k)
    return [tuple(o[:nd]) for o in orders]


@dataclass(frozen=True, eq=False)
class BezierExtraction:
    """The Bézier extraction of a spline (:func:`extract`); arrays read-only.

    Attributes
    ----------
    degree : tuple of int
        Per direction.
    operators : tuple of ndarray
        Per direction, shape ``(elements_d, p + 1, p + 1)``: ``C^e``, whose
        row ``i`` holds the Bernstein coefficients of the span's ``i``-th
        non-zero B-spline, ``N_{s-p+i} = sum_j C[i, j] B_{j,p}`` (Borden et
        al. 2011, eq. 9). The element operator is their Kronecker product
        (:meth:`operator`).
    spans : tuple of tuple of int
        Per direction, per element: its knot span index ``s``.
    elements_per_direction : tuple of int
    bounds : ndarray, shape (elements, ndir, 2)
        Each element's parameter box.
    ien : ndarray of int64, shape (elements, nb)
        Per element the flat (C order) indices of its ``nb = prod(p + 1)``
        control points, in local C order.
    points : ndarray, shape (elements, nb, dim)
        Each element's Bézier control points, ``P_b = C^T (w P) / (C^T w)``.
    weights : ndarray, shape (elements, nb), or None
        Their weights ``C^T w``; None for a polynomial spline.
    """

    degree: tuple
    operators: tuple
    spans: tuple
    bounds: np.ndarray
    ien: np.ndarray
    points: np.ndarray
    weights: np.ndarray | None

    @property
    def ndir(self) -> int:
        return len(self.degree)

    @property
    def elements(self) -> int:
        """Number of elements."""
        return self.ien.shape[0]

    @property
    def elements_per_direction(self) -> tuple:
        return tuple(len(s) for s in self.spans)

    def element_index(self, e):
        """The per-direction element indices of element ``e`` (C order)."""
        return tuple(int(i) for i in np.unravel_index(as_int(e, "e"), self.elements_per_direction))

    def operator(self, e) -> np.ndarray:
        """The extraction operator of element ``e``, shape ``(nb, nb)``: the
        Kronecker product of its directions' ``C^e`` (u first), so that the
        element's basis functions are ``C @ B`` for its tensor Bernstein
        polynomials ``B`` in local C order."""
        idx = self.element_index(e)
        c = np.ones((1, 1))
        for d, i in enumerate(idx):
            c = np.kron(c, self.operators[d][i])
        return c


class ElementQuadrature(NamedTuple):
    """A Gauss-Legendre rule on every Bézier element (:func:`element_quadrature`)."""

    #: The reference rule's points on ``[0, 1]^ndir``, shape (nq, ndir), C order.
    reference_points: np.ndarray
    #: Its weights, shape (nq,), summing to 1.
    reference_weights: np.ndarray
    #: Per element and point, the parameters, shape (elements, nq, ndir).
    params: np.ndarray
    #: The points in space, shape (elements, nq, dim).
    points: np.ndarray
    #: ``det J`` of the map from parameters to space, shape (elements, nq):
    #: signed when ``ndir == dim``, else the measure ``sqrt(det J^T J)``.
    det: np.ndarray
    #: ``reference weight * element box measure * |det J|``, shape (elements, nq).
    weights: np.ndarray


def extract(spline) -> BezierExtraction:
    """The Bézier extraction of a curve, surface or solid (Borden et al. 2011).

    Every non-empty knot span of every direction is an element direction;
    the elements are their tensor products, in C order. Per direction the
    extraction operator ``C^e`` of each span writes the span's ``p + 1``
    non-zero B-splines in the Bernstein basis of the span; the element's
    Bézier control points and weights are ``P_b = C^T (w P) / (C^T w)``
    and ``w_b = C^T w`` (homogeneous, so the Bézier element is the spline on
    its span exactly). Closed directions are extracted like open ones (the
    IEN wraps their indices).

    Parameters
    ----------
    spline : BSplineCurve, BSplineSurface or BSplineSolid

    Returns
    -------
    BezierExtraction

    Raises
    ------
    ValueError
        When the elements' control points would exceed the size limit
        (``bsolid.set_limits``).

    Notes
    -----
    ``C^e`` is computed per span as the blossom of the spline at the span's
    ends (de Boor's algorithm with the arguments ``a^(p-j) b^j``), which is
    what Borden et al.'s knot insertion to multiplicity ``p`` produces, and
    serves unclamped and periodic knot vectors too.

    Examples
    --------
    >>> import bsolid
    >>> from bsolid import iga
    >>> c = bsolid.BSplineCurve([[0, 0], [1, 1], [2, 0], [3, 1]], degree=2)
    >>> e = iga.extract(c)
    >>> e.operators[0].round(3).tolist()
    [[[1.0, 0.0, 0.0], [0.0, 1.0, 0.5], [0.0, 0.0, 0.5]], [[0.5, 0.0, 0.0], [0.5, 1.0, 0.0], [0.0, 0.0, 1.0]]]
    >>> e.ien.tolist()
    [[0, 1, 2], [1, 2, 3]]
    """
    d = _core_of(spline).bezier_extraction()
    nd = len(d["degree"])
    bounds = np.empty((int(np.prod([len(s) for s in d["spans"]])), nd, 2))
    grids = np.meshgrid(*[np.arange(len(s)) for s in d["spans"]], indexing="ij")
    for k in range(nd):
        b = np.asarray(d["bounds"][k], dtype=float).reshape(-1, 2)
        bounds[:, k, :] = b[grids[k].ravel()]
    return BezierExtraction(
        degree=tuple(d["degree"]),
        operators=tuple(_readonly(np.asarray(o)) for o in d["operators"]),
        spans=tuple(tuple(s) for s in d["spans"]),
        bounds=_readonly(bounds),
        ien=_readonly(d["ien"]),
        points=_readonly(d["points"]),
        weights=_readonly(d["weights"]),
    )


def element_quadrature(spline, points_per_element=None) -> ElementQuadrature:
    """A Gauss-Legendre rule on every Bézier element of a spline.

    The rule a Galerkin solver uses: per element (C order, as :func:`extract`)
    the tensor Gauss-Legendre points on the element's parameter box, and
    there the physical points, ``det J`` and the weights ``w_ref |box| |det
    J|``. The weights of all elements sum to the volume (area, length):
    :meth:`~bsolid.splines.BSplineSolid.volume` is their sum.

    Parameters
    ----------
    spline : BSplineCurve, BSplineSurface or BSplineSolid
    points_per_element : int or sequence of int, optional
        Gauss points per direction of each element; default ``2 p + 1`` (plus
        6 when rational), the default of :meth:`~bsolid.splines.BSplineSolid.quadrature`.
        ``p + 1`` per direction integrates a stiffness matrix of a polynomial
        spline on an affine map exactly.

    Returns
    -------
    ElementQuadrature

    Raises
    ------
    ValueError
        A count below 1, or a rule above the size limit.
    """
    s = _core_of(spline)
    nd = s.ndir
    if points_per_element is None:
        extra = 6 if s.rational else 0
        nq = [2 * p + 1 + extra for p in s.degree]
    else:
        nq = per_direction(points_per_element, nd, "points_per_element", scalar=lambda v, n: as_int(v, n, minimum=0))
    d = s.element_quadrature(list(nq))
    return ElementQuadrature(*(_readonly(d[k]) for k in ElementQuadrature._fields))


def _core_of(spline):
    from .splines import _TensorProduct

    if not isinstance(spline, _TensorProduct):
        raise TypeError(f"spline must be a BSplineCurve, BSplineSurface or BSplineSolid, got {type(spline).__name__}")
    return spline._s


#: VTK's cell types of Bézier cells, by the number of parametric directions.
VTK_BEZIER_CELL = {1: 75, 2: 77, 3: 79}  # VTK_BEZIER_CURVE, _QUADRILATERAL, _HEXAHEDRON


def _vtk_order(degree):
    """``perm`` with ``perm[vtk_index] = local C-order index`` of a Bézier
    element's points: VTK's own ``PointIndexFromIJK`` of
    vtkHigherOrderHexahedron / vtkHigherOrderQuadrilateral (i along u, j
    along v, k along w); a curve's points are its two ends, then the inside
    ones in order (vtkHigherOrderCurve)."""
    from vtkmodules.vtkCommonDataModel import vtkHigherOrderHexahedron, vtkHigherOrderQuadrilateral

    p1 = [p + 1 for p in degree]
    nb = int(np.prod(p1))
    perm = np.empty(nb, dtype=np.int64)
    for local, ijk in enumerate(np.ndindex(*p1)):
        if len(degree) == 3:
            k = vtkHigherOrderHexahedron.PointIndexFromIJK(*ijk, list(degree))
        elif len(degree) == 2:
            k = vtkHigherOrderQuadrilateral.PointIndexFromIJK(*ijk, list(degree))
        else:
            (i,) = ijk
            k = 0 if i == 0 else 1 if i == degree[0] else i + 1
        perm[k] = local
    return perm


def write_vtk_bezier(path, spline, *, min_degree=2) -> None:
    """Write a spline as exact rational Bézier cells of VTK to a ``.vtu`` file.

    Each Bézier element of :func:`extract` becomes one ``VTK_BEZIER_HEXAHEDRON``
    (79) for a solid, ``VTK_BEZIER_QUADRILATERAL`` (77) for a surface or
    ``VTK_BEZIER_CURVE`` (75) for a curve, its Bézier control points in VTK's
    order (``vtkHigherOrderHexahedron::PointIndexFromIJK``, i along u), the
    cell degrees in the cell array ``HigherOrderDegrees`` and the weights in
    the point array ``RationalWeights`` (1 for a polynomial spline), both set
    as the attributes that ParaView and VTK's cells read. ParaView draws the
    cells curved (raise *Nonlinear Subdivision Level* in its Display panel);
    VTK's own cell functions evaluate them exactly as bsolid does (the tests
    compare to 1e-12). Neighbouring cells share the Bézier points of their
    common face (merged where position and weight agree to 1e-12 of the
    net's size), so VTK sees them connected. Written by VTK's XML writer, atomically: solids as VTU version 2.1
    or later (VTK 9.7 writes 2.3), so that no reader applies the VTK 8 to 9
    node permutation of higher-order hexahedra; VTK writes surfaces and
    curves, which have no such permutation, as version 0.1.

    Parameters
    ----------
    path : str or os.PathLike
        Must end in ``.vtu``.
    spline : BSplineCurve, BSplineSurface or BSplineSolid
        Points in at most 3 dimensions (fewer are padded with zeros); every
        degree at least 1. A closed direction is cut at its knots like an
        open one.
    min_degree : int, default 2
        Directions of a lower degree are elevated to it first (exact: the
        geometry is unchanged). VTK 9.7 evaluates Bézier cells of order 1 in
        some direction right (the tests), but draws their faces wrongly under
        nonlinear subdivision (a stepped, striped hollow cylinder), so the
        default writes every direction at least quadratic; ``min_degree=1``
        writes the spline's own degrees.

    Raises
    ------
    ModuleNotFoundError
        Without the ``vtk`` package (``pip install bsolid[vtk]``).
    ValueError
        Another extension, points in more than 3 dimensions, a degree 0, or
        more elements than the size limit allows (``bsolid.set_limits``).
        Nothing is written.
    """
    import os

    from . import _extras
    from ._files import atomic_target

    s = _core_of(spline)
    if os.path.splitext(os.fspath(path))[1].lower() != ".vtu":
        raise ValueError(f"path must end in .vtu for Bézier cells, got {os.fspath(path)!r}")
    if s.dim > 3:
        raise ValueError(f"VTU holds points of at most 3 coordinates, got {s.dim} (a {type(spline).__name__} in R^{s.dim})")
    if min(s.degree) < 1:
        d = "uvw"[list(s.degree).index(min(s.degree))]
        raise ValueError(f"degree must be at least 1 in every direction for VTK Bézier cells, got degree {tuple(s.degree)} "
                         f"(elevate_degree({d}=1) first)")
    lift = as_int(min_degree, "min_degree", minimum=1)
    _extras.require("vtkmodules", "vtk", "cells='bezier'")
    low = {"uvw"[d]: lift - p for d, p in enumerate(s.degree) if p < lift}
    if low:
        spline = spline.elevate_degree(**low) if s.ndir > 1 else spline.elevate_degree(low["u"])
    from vtkmodules.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkUnstructuredGrid
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridWriter

    ext = extract(spline)
    nel, nb, dim = ext.points.shape
    perm = _vtk_order(ext.degree)
    pts = np.zeros((nel, nb, 3))
    pts[..., :dim] = ext.points[:, perm]
    w = np.ones((nel, nb)) if ext.weights is None else ext.weights[:, perm]
    # elements share the Bézier points of their common faces (equal to
    # rounding): one point for each (x, y, z, w) up to 1e-12 of the net's
    # size, so that VTK sees the cells connected (no inner faces on the
    # surface, smooth normals across cells)
    xw = np.concatenate([pts.reshape(-1, 3), w.reshape(-1, 1)], axis=1)
    size = max(float(np.abs(xw).max()), 1.0)
    _, first, conn = np.unique(np.round(xw / (1e-12 * size)), axis=0, return_index=True, return_inverse=True)
    conn = conn.reshape(-1).astype(np.int64)
    grid = vtkUnstructuredGrid()
    points = vtkPoints()
    points.SetData(numpy_to_vtk(np.ascontiguousarray(pts.reshape(-1, 3)[first]), deep=True))
    grid.SetPoints(points)
    offsets = np.arange(0, nel * nb + 1, nb, dtype=np.int64)
    cells = vtkCellArray()
    cells.SetData(numpy_to_vtkIdTypeArray(offsets, deep=True), numpy_to_vtkIdTypeArray(conn, deep=True))
    grid.SetCells(VTK_BEZIER_CELL[ext.ndir], cells)
    weights = numpy_to_vtk(np.ascontiguousarray(w.ravel()[first]), deep=True)
    weights.SetName("RationalWeights")
    grid.GetPointData().SetRationalWeights(weights)
    deg = np.zeros((nel, 3))
    deg[:, : ext.ndir] = ext.degree
    degrees = numpy_to_vtk(deg, deep=True)
    degrees.SetName("HigherOrderDegrees")
    grid.GetCellData().SetHigherOrderDegrees(degrees)
    with atomic_target(path) as tmp:
        writer = vtkXMLUnstructuredGridWriter()
        writer.SetFileName(tmp)
        writer.SetInputData(grid)
        writer.SetDataModeToBinary()
        if not writer.Write():
            raise OSError(f"VTK could not write {os.fspath(path)!r}")
