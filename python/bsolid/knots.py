"""Knot vectors: the rules and the standard ones.

>>> from bsolid import knots
>>> knots.clamped_uniform(5, 2)
array([0.        , 0.        , 0.        , 0.33333333, 0.66666667,
       1.        , 1.        , 1.        ])
>>> knots.periodic_uniform(4, 1)
array([-0.25,  0.  ,  0.25,  0.5 ,  0.75,  1.  ,  1.25])
>>> knots.validate([0, 0, 1, 1], n=3, degree=2)
Traceback (most recent call last):
...
ValueError: the spline has 3 control points and degree 2, so it needs 6 knots, got 4
"""

from __future__ import annotations

import numpy as np

from . import _core
from ._convert import as_bool, as_float_array, as_int

__all__ = ["clamped_uniform", "periodic_uniform", "validate"]


def clamped_uniform(n, degree) -> np.ndarray:
    """The clamped uniform knot vector on [0, 1] for ``n`` control points
    (Mathematica's ``SplineKnots -> Automatic``): ``degree + 1`` zeros, the
    interior knots ``i / (n - degree)``, ``degree + 1`` ones."""
    return np.array(_core.default_knots(as_int(n, "n"), as_int(degree, "degree"), False))


def periodic_uniform(n, degree) -> np.ndarray:
    """The uniform periodic knot vector of a closed direction with ``n``
    control points: ``n + 2 degree + 1`` knots ``(i - degree) / n``, domain [0, 1]."""
    return np.array(_core.default_knots(as_int(n, "n"), as_int(degree, "degree"), True))


def validate(knots, n, degree, closed=False) -> None:
    """Raise ValueError unless ``knots`` is a valid knot vector for ``n``
    control points of degree ``degree`` (``closed``: of the wrapped periodic net).

    The rules: exactly ``n + degree + 1`` knots (``n + 2 degree + 1`` when
    closed), finite, non-decreasing, a non-empty domain
    ``knots[degree] < knots[n]``, end values repeated at most ``degree + 1``
    times and interior values at most ``max(degree, 1)`` times; a closed
    direction's spacing must repeat with period ``n``.
    """
    k = as_float_array(knots, "knots")
    if k.ndim != 1:
        raise ValueError(f"knots must be a flat sequence of numbers, got shape {k.shape}")
    _core.validate_knots(k.tolist(), as_int(n, "n"), as_int(degree, "degree"), as_bool(closed, "closed"))
