"""Hypothesis strategies for valid splines and their parameters.

Knot vectors are non-uniform, clamped or not, with repeated interior knots up
to the degree, over a random domain; weights span [0.2, 5]; directions may be
closed (periodic). Every strategy draws from a seeded Hypothesis database, so
failures replay.
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

import bsolid

CLASSES = {1: bsolid.BSplineCurve, 2: bsolid.BSplineSurface, 3: bsolid.BSplineSolid}


@st.composite
def knot_vectors(draw, n: int, degree: int, clamped: bool | None = None):
    """A valid open knot vector for ``n`` control points of degree ``degree``."""
    p = degree
    lo = draw(st.floats(-5, 5, allow_nan=False))
    length = draw(st.floats(0.25, 10))
    n_int = n - p - 1
    # interior knots on an integer lattice, repeated up to max(p, 1) times
    ticks, t = [], 0
    while len(ticks) < n_int:
        t += draw(st.integers(1, 3))
        m = min(draw(st.integers(1, max(p, 1))), n_int - len(ticks))
        ticks += [t] * m
    top = t + draw(st.integers(1, 3))
    interior = [lo + length * t / top for t in ticks]
    hi = lo + length
    if clamped is None:
        clamped = draw(st.booleans())
    if clamped:
        return [lo] * (p + 1) + interior + [hi] * (p + 1)
    step = length / top
    left = [lo - step * (p - i) for i in range(p)]
    right = [hi + step * (i + 1) for i in range(p)]
    return left + [lo] + interior + [hi] + right


@st.composite
def splines(draw, ndir=None, rational=None, closed=None, max_n=6, max_degree=4, dim=None):
    """A random valid spline (curve, surface or solid)."""
    if ndir is None:
        ndir = draw(st.integers(1, 3))
    if dim is None:
        dim = draw(st.integers(1, 3)) if ndir < 3 else 3
    degrees, ns, knots, closed_ = [], [], [], []
    for _ in range(ndir):
        c = draw(st.booleans()) if closed is None else closed
        p = draw(st.integers(1 if c else 0, max_degree))
        n = draw(st.integers(p + 1, max(p + 1, max_n)))
        degrees.append(p)
        ns.append(n)
        closed_.append(c)
        knots.append(None if c else draw(knot_vectors(n, p)))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    cp = rng.uniform(-3, 3, size=(*ns, dim))
    is_rational = draw(st.booleans()) if rational is None else rational
    weights = rng.uniform(0.2, 5.0, size=ns) if is_rational else None
    cls = CLASSES[ndir]
    return cls(cp, degree=degrees, knots=knots, weights=weights, closed=closed_)


def random_params(spline, count: int, seed: int) -> np.ndarray:
    """``count`` parameter rows inside the domain, including its corners."""
    rng = np.random.default_rng(seed)
    doms = [spline.domain] if spline._NDIR == 1 else list(spline.domain)
    cols = []
    for lo, hi in doms:
        c = rng.uniform(lo, hi, count)
        c[:2] = lo, hi
        cols.append(c)
    return np.stack(cols, axis=-1)


def scale(spline) -> float:
    """Size of the model: the largest absolute control-point coordinate (at least 1)."""
    return max(1.0, float(np.abs(spline.control_points).max()))
