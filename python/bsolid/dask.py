"""Chunked, lazy evaluation with Dask: grids and point sets larger than memory,
on threads or on a ``dask.distributed`` cluster, written to zarr.

Every block is one call of the core on that block (the same kernel as the
in-memory call), so the results equal the in-memory ones bit for bit, for
any chunking. The spline travels to the workers by pickle (its control net,
knots and weights: a few kilobytes for a typical solid). Errors are the
in-memory ones, the same ``ValueError`` with the same message: the grid
parameters of :func:`evaluate_grid` and :func:`jacobian_determinant_grid`
are checked before the graph is built; the rows of :func:`evaluate` (a dask
array, perhaps not computed yet) are checked when their block is computed,
the row counted in the whole array. Bad chunks, a spline of the wrong kind,
parameters of the wrong shape or dtype and a zarr path that exists are
refused before any work starts.

Needs the extra ``bsolid[dask]`` (dask[array], distributed, zarr).

>>> import numpy as np
>>> import bsolid.dask as bd
>>> from bsolid import shapes
>>> t = shapes.torus()
>>> u = v = w = np.linspace(0, 1, 30)
>>> X = bd.evaluate_grid(t, u, v, w, chunks=(10, 15, 30))
>>> X
dask.array<..., shape=(30, 30, 30, 3), dtype=float64, chunksize=(10, 15, 30, 3), chunktype=numpy.ndarray>
>>> np.array_equal(X.compute(), t.evaluate_grid(u, v, w))
True
"""

from __future__ import annotations

import os
import re
import warnings

import numpy as np

from ._convert import as_float_array
from ._extras import require
from .analysis import VOXEL_BOXES, Voxels, _occupancy, _voxel_grid
from .splines import BSplineCurve, BSplineSolid, BSplineSurface

__all__ = ["evaluate_grid", "evaluate", "jacobian_determinant_grid", "voxelize", "to_zarr", "Voxels", "VOXEL_BOXES"]

_NAMES = "uvw"


def _da(what):
    return require("dask.array", "dask", what)


def _spline(s, kinds=(BSplineCurve, BSplineSurface, BSplineSolid), name="spline"):
    if not isinstance(s, kinds):
        raise TypeError(f"{name} must be a {' or '.join(k.__name__ for k in kinds)}, got {type(s).__name__}")
    return s


def _chunk_sizes(chunks, shape, name="chunks"):
    """``chunks`` as dask's normalised tuple of tuples, after the rule: one
    positive integer for every axis, one per axis, or one tuple of positive
    integers per axis that sums to the axis' length."""
    nd = len(shape)
    items = [chunks] * nd if isinstance(chunks, (int, np.integer)) and not isinstance(chunks, bool) else chunks
    if not isinstance(items, (list, tuple)) or len(items) != nd:
        raise ValueError(f"{name} must be a positive integer or one per axis ({nd}), got {chunks!r}")
    out = []
    for a, (c, n) in enumerate(zip(items, shape)):
        sizes = [c] if isinstance(c, (int, np.integer)) and not isinstance(c, bool) else c
        if not isinstance(sizes, (list, tuple)) or not sizes or not all(
            isinstance(x, (int, np.integer)) and not isinstance(x, bool) and x >= 1 for x in sizes
        ):
            raise ValueError(f"{name}[{a}] must be a positive integer or a tuple of them, got {c!r}")
        if len(sizes) == 1:
            k = int(sizes[0])
            out.append(tuple([k] * (n // k) + ([n % k] if n % k else [])) or (0,))
        else:
            if sum(sizes) != n:
                raise ValueError(f"{name}[{a}] must sum to the axis length {n}, got {tuple(sizes)} (sum {sum(sizes)})")
            out.append(tuple(int(x) for x in sizes))
    return tuple(out)


def _check_grid(spline, arrs, deriv):
    """The in-memory call's own checks, on a thin grid per direction (all of
    one direction's values, one of the others'): the same ValueError and
    message as ``spline.evaluate_grid`` before any block runs."""
    if any(len(a) == 0 for a in arrs):
        spline.evaluate_grid(*arrs, deriv=deriv)
        return
    for d in range(len(arrs)):
        spline.evaluate_grid(*[a if e == d else a[:1] for e, a in enumerate(arrs)], deriv=deriv)


def _blockwise(da, *args, **kwargs):
    """``da.blockwise`` for a tensor grid: its blocks are the products of the
    1-D blocks, so dask's warning about the growing number of chunks is the
    point here, not a problem."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", da.PerformanceWarning)
        return da.blockwise(*args, **kwargs)


def _grid_block(*blocks, spline, deriv):
    return spline.evaluate_grid(*blocks, deriv=deriv)


def evaluate_grid(spline, *grids, chunks, deriv=None):
    """The spline (or one mixed derivative) on the tensor grid of 1-D
    parameter arrays, as a lazy dask array of shape ``(len(u), [len(v),
    [len(w),]] dim)``, chunked along the parameter axes by ``chunks`` (one
    positive integer, one per axis, or explicit block sizes per axis).

    Each block is ``spline.evaluate_grid`` on its slices of the grids, so the
    result equals the in-memory one bit for bit."""
    da = _da("bsolid.dask.evaluate_grid")
    _spline(spline)
    arrs = spline._grid_arrays(grids)
    sizes = _chunk_sizes(chunks, [len(a) for a in arrs])
    _check_grid(spline, arrs, deriv)
    nd = spline._NDIR
    axes = "ijk"[:nd]
    args = []
    for d, a in enumerate(arrs):
        args += [da.from_array(a, chunks=(sizes[d],)), axes[d]]
    return _blockwise(da, _grid_block, axes + "c", *args, new_axes={"c": spline.dim}, dtype=np.float64,
                        spline=spline, deriv=None if deriv is None else spline._deriv(deriv), concatenate=True)


_AT_PARAMS = re.compile(r"at params\[(\d+)")


def _points_block(block, kind, spline, block_info=None):
    offset = block_info[0]["array-location"][0][0] if block_info else 0
    if spline._NDIR == 1:
        block = block[:, 0]  # a curve's (k,) parameters: (k, dim) points
    try:
        if kind == "evaluate":
            return spline.evaluate(block)
        return spline.jacobian_determinant(block)
    except ValueError as exc:
        # the message names the row in the whole array, as in memory
        msg = _AT_PARAMS.sub(lambda m: f"at params[{int(m.group(1)) + offset}", str(exc))
        raise ValueError(msg) from None


def evaluate(spline, params, chunks=None):
    """The spline at rows of parameters, a lazy (N, dim) dask array.

    ``params`` is a dask array (or array like) of float64 of shape (N, ndir);
    for a curve also (N,), as ``curve.evaluate`` takes it. ``chunks`` counts
    rows only (the ndir columns are always one block): a positive integer
    (rows per block) or a tuple of positive row sizes that sums to N; None
    keeps a dask array's own row blocks (``"auto"`` for an array like). A
    tuple is always row sizes, so dask's ``(rows, ncols)`` is refused with a
    message saying to pass the rows alone (unless it sums to N, when it is
    two blocks of rows). Bad chunks, dtype or shape are refused before any
    work starts.

    Each block is ``spline.evaluate`` on its rows, so the result equals the
    in-memory one bit for bit. A parameter outside the domain (or not
    finite) raises, when its block is computed, the in-memory ``ValueError``
    with the same message (the row counted in the whole array)."""
    da = _da("bsolid.dask.evaluate")
    _spline(spline)
    p = _rows(da, spline, params, chunks)
    return p.map_blocks(_points_block, "evaluate", spline=spline, chunks=(p.chunks[0], (spline.dim,)), dtype=np.float64)


def _positive(x):
    return isinstance(x, (int, np.integer)) and not isinstance(x, bool) and x >= 1


def _row_chunks(chunks, n, ncols):
    """The rule for the rows of :func:`evaluate`: a positive integer or a
    tuple of positive row sizes that sums to ``n``; the sizes as a tuple."""
    if _positive(chunks):
        return _chunk_sizes(int(chunks), (n,))[0]
    seq = isinstance(chunks, (list, tuple))
    hint = ""
    last = chunks[-1] if seq and len(chunks) == 2 else None
    if (_positive(last) and last == ncols) or (isinstance(last, (list, tuple)) and list(last) == [ncols]):
        hint = (f"; chunks counts rows only (the {ncols} columns are always one block), "
                f"so for dask's (rows, columns) pass the rows alone: chunks={chunks[0]!r}")
    if seq and chunks and all(_positive(x) for x in chunks):
        if sum(chunks) == n:
            return tuple(int(x) for x in chunks)
        raise ValueError(f"chunks must sum to the number of rows {n}, got {tuple(chunks)} (sum {sum(chunks)}){hint}")
    raise ValueError(f"chunks must be a positive integer (rows per block) or a tuple of positive row sizes "
                     f"summing to the number of rows {n}, got {chunks!r}{hint}")


def _rows(da, spline, params, chunks):
    nd = spline._NDIR
    if isinstance(params, da.Array):
        if params.dtype != np.float64:
            raise ValueError(f"params must be a float64 dask array, got dtype {params.dtype}")
    else:
        params = as_float_array(params, "params")
    shape = params.shape
    if nd == 1 and params.ndim == 1:
        params = params[:, None]  # a curve's (N,) parameters, as in memory
    if params.ndim != 2 or params.shape[1] != nd:
        also = " or (N,)" if nd == 1 else ""
        raise ValueError(f"params must have shape (N, {nd}){also} for a {type(spline).__name__}, got shape {shape}")
    rows = None if chunks is None else _row_chunks(chunks, params.shape[0], nd)
    if not isinstance(params, da.Array):
        return da.from_array(params, chunks=("auto" if rows is None else rows, -1))
    return params.rechunk({1: -1} if rows is None else (rows, -1))


def _det_block(gu, gv, gw, solid):
    u, v, w = np.meshgrid(gu, gv, gw, indexing="ij")
    p = np.stack([u.ravel(), v.ravel(), w.ravel()], axis=-1)
    return solid.jacobian_determinant(p).reshape(u.shape)


def jacobian_determinant_grid(solid, u, v, w, *, chunks):
    """``det J`` of a solid on the tensor grid of ``u``, ``v``, ``w``, a lazy
    (len(u), len(v), len(w)) dask array: the validity of a solid too large to
    sample in memory. Each block is ``solid.jacobian_determinant`` on its
    points, so it equals the in-memory values bit for bit. Bad chunks and a
    grid parameter outside the domain (or not finite) are refused before the
    graph is built, the latter with the ``ValueError`` and message of
    ``solid.evaluate_grid(u, v, w)``."""
    da = _da("bsolid.dask.jacobian_determinant_grid")
    _spline(solid, (BSplineSolid,), "solid")
    arrs = solid._grid_arrays((u, v, w))
    sizes = _chunk_sizes(chunks, [len(a) for a in arrs])
    _check_grid(solid, arrs, None)
    args = []
    for d, a in enumerate(arrs):
        args += [da.from_array(a, chunks=(sizes[d],)), "ijk"[d]]
    return _blockwise(da, _det_block, "ijk", *args, dtype=np.float64, solid=solid, concatenate=True)


def _voxel_block(ix, iy, iz, solid, origin, pitch, tol):
    shape = (len(ix), len(iy), len(iz))
    if 0 in shape:
        return np.zeros(shape, dtype=bool)
    first = [int(ix[0]), int(iy[0]), int(iz[0])]
    out, _ = _occupancy(solid, pitch, tol).classify([float(x) for x in origin], first, list(shape))
    return out


def voxelize(solid, pitch=None, shape=None, *, chunks, tol=None) -> Voxels:
    """Occupancy of the solid on a world-space grid of voxel centres over its
    control net's bounding box: ``pitch`` (one size, or one per axis) or
    ``shape`` (the number of voxels per axis), one of them. A voxel is inside
    when an inversion of its centre converges (to ``tol``, the inversion's
    default when None) at parameters in the domain, as
    ``solid.invert(centres, tol).converged`` says, found without inverting
    most centres (the core's ``voxel`` module, docs/scale.md "Voxelising"):

    - a centre in no box of the solid's sub-cells (about ``VOXEL_BOXES``)
      is outside;
    - when the solid does not fold (its validity report is valid or
      left-handed), a box of voxels that meets no box of the boundary's
      patches (about two voxels across) takes the occupancy of one of its
      centres: inside the solid, or outside, throughout;
    - the other centres, those within a few voxels of the boundary, are
      tested one by one: Newton's method in the sub-cells whose box holds
      the centre, and the general inversion for a centre none of them
      settles.

    Returns :class:`~bsolid.analysis.Voxels` with a lazy boolean array; each
    block is one call of the core. ``solid.voxelize(...)`` is the same in
    memory, without dask."""
    da = _da("bsolid.dask.voxelize")
    n, origin, step, tol = _voxel_grid(solid, pitch, shape, tol)
    sizes = _chunk_sizes(chunks, [int(v) for v in n])
    _occupancy(solid, step, tol)  # its errors now, before any block
    args = []
    for d in range(3):
        args += [da.arange(int(n[d]), chunks=(sizes[d],)), "ijk"[d]]
    occ = _blockwise(da, _voxel_block, "ijk", *args, dtype=bool, solid=solid, origin=origin, pitch=step,
                     tol=tol, concatenate=True)
    return Voxels(occ, origin, step)


#: dask ``to_zarr`` arguments that write into an existing store: with them
#: the store is written in place, not through a temporary directory.
_IN_PLACE = ("component", "region", "append_dim", "mode")


def to_zarr(x, path, *, overwrite=False, attrs=None, **kwargs):
    """Write a dask array to a zarr store at ``path`` block by block (dask's
    ``to_zarr``: at most a few blocks in memory at once). An existing path is
    refused unless ``overwrite=True``, before any work.

    A local store is written atomically: into a hidden directory beside
    ``path``, renamed to ``path`` only when every block is written, so a
    failed or interrupted write leaves no store and an old store at ``path``
    stays whole. ``attrs`` (a dict) are stored with the array. A URL
    (``"s3://..."``), ``compute=False`` or an argument that writes into an
    existing store (``component=``, ``region=``) writes in place."""
    import secrets
    import shutil
    import time

    _da("bsolid.dask.to_zarr")
    zarr = require("zarr", "dask", "bsolid.dask.to_zarr")
    p = os.fspath(path)
    if os.path.exists(p) and not overwrite:
        raise ValueError(f"path {str(path)!r} exists; pass overwrite=True to replace it")
    if attrs is not None and not isinstance(attrs, dict):
        raise TypeError(f"attrs must be a dict, got {type(attrs).__name__}")
    if "://" in p or kwargs.get("compute", True) is False or any(k in kwargs for k in _IN_PLACE):
        out = x.to_zarr(p, overwrite=overwrite, **kwargs)
        if attrs:
            zarr.open(p, mode="r+").attrs.update(attrs)
        return out
    full = os.path.abspath(p.rstrip(os.sep) or p)
    parent = os.path.dirname(full)
    os.makedirs(parent, exist_ok=True)
    # a hidden sibling (the same file system, so the rename is atomic), made
    # with the mode a store made in place would have
    tmp = os.path.join(parent, f".{os.path.basename(full)}.{secrets.token_hex(6)}.tmp")
    os.mkdir(tmp)
    try:
        out = x.to_zarr(tmp, overwrite=True, **kwargs)
        if attrs:
            zarr.open(tmp, mode="r+").attrs.update(attrs)
        if not os.path.exists(full):
            os.rename(tmp, full)
        elif not overwrite:
            raise ValueError(f"path {str(path)!r} exists; pass overwrite=True to replace it")
        else:
            old = tmp + ".old"
            os.rename(full, old)
            try:
                os.rename(tmp, full)
            except BaseException:
                os.rename(old, full)  # the old store back where it was
                raise
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        # blocks still running on other threads may write for a moment after
        # the first error: remove until the directory stays gone
        for _ in range(100):
            shutil.rmtree(tmp, ignore_errors=True)
            time.sleep(0.02)
            if not os.path.exists(tmp):
                break
        raise
    return out
