"""Validity of solids (where the Jacobian determinant folds or degenerates)
and their voxel occupancy."""

from __future__ import annotations

import pickle
import threading
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from . import _core
from ._convert import as_float_array

__all__ = ["Cell", "ValidityReport", "Voxels", "VOXEL_BOXES"]


@dataclass(frozen=True)
class Cell:
    """One knot-span cell of a solid and its sampled ``det J``."""

    index: tuple
    bounds: tuple
    min_det: float
    max_det: float
    argmin: tuple
    min_abs_boundary: float


@dataclass(frozen=True)
class ValidityReport:
    """``det J`` over all knot-span cells.

    ``orientation`` is +1 when ``det J > 0`` (right-handed parametrisation), -1
    when it is negative. ``folded`` lists the cells whose interior samples have
    the other sign or vanish (the map folds over itself there); ``degenerate``
    the cells where ``|det J|`` vanishes on the cell boundary (a collapsed face,
    axis or pole: the solid is still valid). ``valid`` is ``not folded``.

    ``status`` is the core's classification, what the report's first line
    says: ``"valid"`` (right-handed, not folded), ``"left-handed"`` (not
    folded, but ``det J < 0`` everywhere: a valid solid that isogeometric
    codes reject, since they expect ``det J > 0``; ``reverse(u=True)`` turns
    it) or ``"folded"``.
    """

    valid: bool
    orientation: int
    min_det: float
    max_det: float
    folded: list = field(default_factory=list)
    degenerate: list = field(default_factory=list)
    cells: int = 0
    status: str = "valid"

    @property
    def right_handed(self) -> bool:
        """``det J > 0``: the orientation isogeometric codes expect."""
        return self.orientation > 0

    @classmethod
    def _from_core(cls, v):
        """The report from the core's classification (``_core`` ``validity``)."""
        valid, orientation, lo, hi, folded, degenerate, raw, status = v
        cells = [Cell(tuple(i), tuple(map(tuple, b)), a, z, tuple(m), mb) for i, b, a, z, m, mb in raw]
        return cls(valid, orientation, lo, hi, [cells[i] for i in folded], [cells[i] for i in degenerate], len(cells), status)

    def __str__(self):
        word = {"valid": "valid", "left-handed": "valid but left-handed (det J < 0; reverse(u=True) makes it right-handed)"}.get(self.status, "NOT valid (folded)")
        head = f"{word}: {self.cells} cells, det J in [{self.min_det:.4g}, {self.max_det:.4g}]"
        lines = [head]
        for c in self.folded[:10]:
            lines.append(f"  folded cell {c.index}: min det J {c.min_det:.4g} at (u, v, w) = {tuple(round(x, 6) for x in c.argmin)}")
        if self.degenerate:
            lines.append(f"  {len(self.degenerate)} cell(s) with a degenerate boundary (collapsed face, axis or pole)")
        return "\n".join(lines)


class Voxels(NamedTuple):
    """What ``solid.voxelize`` and ``bsolid.dask.voxelize`` return:
    ``occupancy`` (a boolean array, numpy in memory or dask lazily, True
    where the voxel's centre is inside the solid), the world position of the
    first voxel's centre ``origin`` and the voxel size ``pitch`` (3 each):
    voxel ``(i, j, k)`` is centred at ``origin + (i, j, k) * pitch``."""

    occupancy: object
    origin: np.ndarray
    pitch: np.ndarray


#: About this many sub-cells of the solid (the knot-span cells cut alike by
#: knot insertion, the same geometry) give the boxes of the first test: a
#: centre in none of them is outside, and the Newton test of a centre runs
#: only in the sub-cells whose box holds it.
VOXEL_BOXES = 32768

# one occupancy test per (solid, pitch, tol) and process: blocks of one
# voxelisation share it, on threads and on each worker
_OCCUPANCY = {}
_OCCUPANCY_KEPT = 4
_OCCUPANCY_LOCK = threading.Lock()


def _occupancy(solid, pitch, tol):
    key = (pickle.dumps(solid), np.asarray(pitch, dtype=float).tobytes(), tol)
    with _OCCUPANCY_LOCK:
        occ = _OCCUPANCY.get(key)
    if occ is None:
        occ = _core.Occupancy(solid._s, [float(h) for h in pitch], tol, VOXEL_BOXES)
        with _OCCUPANCY_LOCK:
            while len(_OCCUPANCY) >= _OCCUPANCY_KEPT:
                _OCCUPANCY.pop(next(iter(_OCCUPANCY)), None)
            occ = _OCCUPANCY.setdefault(key, occ)
    return occ


def _voxel_grid(solid, pitch, shape, tol):
    """The voxel grid over the control net's bounding box by the rules of
    ``voxelize``: ``(counts (3,), origin (3,), pitch (3,), tol)``, every
    argument checked."""
    from .splines import BSplineSolid

    if not isinstance(solid, BSplineSolid):
        raise TypeError(f"solid must be a BSplineSolid, got {type(solid).__name__}")
    if solid.dim != 3:
        raise ValueError(f"solid must be in 3-D space to voxelize, got dim {solid.dim}")
    if (pitch is None) == (shape is None):
        raise ValueError("voxelize needs exactly one of pitch= or shape=")
    pts = np.asarray(solid.control_points).reshape(-1, 3)
    box_lo, box_hi = pts.min(axis=0), pts.max(axis=0)
    with np.errstate(over="ignore"):
        extent = box_hi - box_lo
    if not np.isfinite(extent).all():
        raise ValueError(f"solid's control-net box from {box_lo.tolist()} to {box_hi.tolist()} is wider than the largest float; "
                         "scale the solid to voxelize it")
    if shape is not None:
        n = np.asarray(shape, dtype=object).ravel()
        n = np.repeat(n, 3) if n.size == 1 else n
        if n.size != 3 or not all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v >= 1 for v in n):
            raise ValueError(f"shape must be a positive integer or 3 of them, got {shape!r}")
        n = np.array([int(v) for v in n])
        step = np.where(extent > 0, extent / n, 1.0)
    else:
        step = as_float_array(pitch, "pitch").astype(float).ravel()
        step = np.repeat(step, 3) if step.size == 1 else step
        if step.size != 3 or not (np.isfinite(step).all() and (step > 0).all()):
            raise ValueError(f"pitch must be positive and finite, one value or 3, got {pitch!r}")
        counts = np.maximum(1.0, np.ceil(extent / step))
        if not (counts <= 2.0**40).all():
            raise ValueError(f"pitch {pitch!r} gives {' x '.join(f'{c:.3g}' for c in counts)} voxels, far beyond any grid; "
                             "pass a larger pitch")
        n = counts.astype(np.int64)
    if tol is not None:
        t = as_float_array(tol, "tol")
        if t.ndim != 0 or not (np.isfinite(t) and t > 0):
            raise ValueError(f"tol must be one positive finite number, got {tol!r}")
        tol = float(t)
    return n, box_lo + step / 2, step, tol


#: Voxels per slab when ``_voxelize`` reports progress.
VOXEL_SLAB = 1 << 22


def _voxelize(solid, pitch, shape, tol, progress=None):
    """``solid.voxelize``: the occupancy in memory, in one call of the core,
    or with ``progress(done, total, what)`` in slabs of layers (the same
    bits: the occupancy does not depend on the cut)."""
    n, origin, step, tol = _voxel_grid(solid, pitch, shape, tol)
    n = [int(k) for k in n]
    _core.check_voxels(n)
    test = _occupancy(solid, step, tol)
    at = [float(x) for x in origin]
    if progress is None:
        occ, _ = test.classify(at, [0, 0, 0], n)
        return Voxels(occ, origin, step)
    occ = np.empty(n, dtype=bool)
    rows = max(1, VOXEL_SLAB // max(n[1] * n[2], 1))
    for i0 in range(0, n[0], rows):
        progress(i0, n[0], "layers")
        k = min(rows, n[0] - i0)
        occ[i0:i0 + k], _ = test.classify(at, [i0, 0, 0], [k, n[1], n[2]])
    progress(n[0], n[0], "done")
    return Voxels(occ, origin, step)
