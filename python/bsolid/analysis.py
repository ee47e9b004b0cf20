"""Validity of solids: where the Jacobian determinant folds or degenerates."""

from __future__ import annotations

from dataclasses import dataclass, field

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
