"""Validity of solids: where the Jacobian determinant folds or degenerates."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Cell", "ValidityReport"]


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
    """

    valid: bool
    orientation: int
    min_det: float
    max_det: float
    folded: list = field(default_factory=list)
    degenerate: list = field(default_factory=list)
    cells: int = 0

    @classmethod
    def from_cells(cls, raw, solid):
        cells = [Cell(tuple(i), tuple(map(tuple, b)), lo, hi, tuple(a), mb) for i, b, lo, hi, a, mb in raw]
        lo = min(c.min_det for c in cells)
        hi = max(c.max_det for c in cells)
        orientation = 1 if abs(hi) >= abs(lo) else -1
        size = max(1.0, float(np.abs(solid.control_points).max()))
        eps = 1e-12 * size**3
        if orientation > 0:
            folded = [c for c in cells if not (c.min_det > eps)]
        else:
            folded = [c for c in cells if not (c.max_det < -eps)]
        degenerate = [c for c in cells if c.min_abs_boundary <= eps]
        return cls(not folded, orientation, lo, hi, folded, degenerate, len(cells))

    def __str__(self):
        head = f"{'valid' if self.valid else 'NOT valid'}: {self.cells} cells, det J in [{self.min_det:.4g}, {self.max_det:.4g}]"
        lines = [head]
        for c in self.folded[:10]:
            lines.append(f"  folded cell {c.index}: min det J {c.min_det:.4g} at (u, v, w) = {tuple(round(x, 6) for x in c.argmin)}")
        if self.degenerate:
            lines.append(f"  {len(self.degenerate)} cell(s) with a degenerate boundary (collapsed face, axis or pole)")
        return "\n".join(lines)
