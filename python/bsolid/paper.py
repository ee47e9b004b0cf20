"""The examples of the paper "Bspline solids manipulation with Mathematica"
(Ipanaqué, Velezmoro, Urbina), with the paper's own data and options.

Each function returns the bsolid object of one input cell; ``In[..]`` names
the cell. ``python -m bsolid.paper`` (what ``make demo`` runs) evaluates them
all and prints a summary, checking each against the paper's own formula
(the explicit sums of In[18] / In[29] over ``BSplineBasis``).

>>> from bsolid import paper
>>> paper.ring_solid()
BSplineSolid(shape=(3, 9, 3), dim=3, degree=(2, 2, 2), domain=[0, 1] x [0, 7] x [0, 1])
>>> paper.sample(paper.ring_surface(), paper.RING_SURFACE_PLOT_POINTS).shape
(35, 5, 2)
"""

from __future__ import annotations

import itertools
import sys

import numpy as np

from .splines import BSplineCurve, BSplineSolid, BSplineSurface, basis

__all__ = [
    "BASIS_KNOTS",
    "curve_2d",
    "curve_3d",
    "random_surface",
    "ring_surface",
    "ring_solid",
    "first_example_points",
    "first_example",
    "nurbs_weights",
    "nurbs_example",
    "sample",
    "explicit_sum",
    "main",
]

#: In[1]: the knot vector of Fig. 1, used with degree 2 and index 2.
BASIS_KNOTS = (0, 0, 0, 1, 2, 3, 3, 3)

#: In[13]: the flat ring's 9 x 3 control points in the plane (rows run around the ring).
RING_POINTS_2D = [
    [[-2, 0], [-3 / 2, 0], [-1, 0]],
    [[-2, -2], [-3 / 2, -3 / 2], [-1, -1]],
    [[0, -2], [0, -3 / 2], [0, -1]],
    [[2, -2], [3 / 2, -3 / 2], [1, -1]],
    [[2, 0], [3 / 2, 0], [1, 0]],
    [[2, 2], [3 / 2, 3 / 2], [1, 1]],
    [[0, 2], [0, 3 / 2], [0, 1]],
    [[-2, 2], [-3 / 2, 3 / 2], [-1, 1]],
    [[-2, 0], [-3 / 2, 0], [-1, 0]],
]
#: In[14]: knots of the flat ring.
RING_SURFACE_KNOTS = ([0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 7, 7], [0, 0, 0, 1, 1, 1])
#: In[14]: PlotPoints of the flat ring.
RING_SURFACE_PLOT_POINTS = (35, 5)
#: In[24]: knots of the spatial ring solid.
RING_SOLID_KNOTS = ([0, 0, 0, 1, 1, 1], [0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 7, 7], [0, 0, 0, 1, 1, 1])
#: In[24]: PlotPoints of the spatial ring solid.
RING_SOLID_PLOT_POINTS = (5, 35, 5)
#: In[41]: PlotPoints of the NURBS example.
NURBS_PLOT_POINTS = (30, 10, 10)
#: In[35]: the view point of Figs. 5 and 6.
VIEW_POINT = (3.0, -1.6, 0.8)


def curve_2d() -> BSplineCurve:
    """In[5]: ``BSplineCurve[pts]`` in the plane (Mathematica's default degree 3)."""
    return BSplineCurve([[0, 0], [1, 1], [2, -1], [3, 0], [4, -2], [5, 1]])


def curve_3d() -> BSplineCurve:
    """In[7]: ``BSplineCurve[pts]`` in space."""
    return BSplineCurve([[0, 0, 0], [1, 1, 1], [2, -1, 1], [3, 0, 2], [4, 1, 1]])


def random_surface(seed: int = 0) -> BSplineSurface:
    """In[9]: ``Table[{i, j, RandomReal[{-1, 1}]}, {i, 5}, {j, 5}]`` as a
    ``BSplineSurface``, with a seeded generator instead of Mathematica's."""
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(1, 6), np.arange(1, 6), indexing="ij")
    pts = np.stack([i, j, rng.uniform(-1, 1, size=(5, 5))], axis=-1)
    return BSplineSurface(pts)


def ring_surface() -> BSplineSurface:
    """In[13]-In[14]: the flat ring, 9 x 3 points in the plane, degree 2, unit weights."""
    return BSplineSurface(RING_POINTS_2D, degree=2, knots=RING_SURFACE_KNOTS)


def ring_solid() -> BSplineSolid:
    """In[23]-In[24]: the spatial ring, the flat ring's net stacked at z = 0, 1, 2
    (3 x 9 x 3 points, axis 0 runs along z)."""
    ring = np.array(RING_POINTS_2D, dtype=float)
    pts = np.stack([np.concatenate([ring, np.full(ring.shape[:2] + (1,), z)], axis=-1) for z in (0, 1, 2)])
    return BSplineSolid(pts, degree=2, knots=RING_SOLID_KNOTS)


def first_example_points() -> np.ndarray:
    """In[34]: ``Table[{u, 1/(1+u^2+v^2), 1/(1+u^2+w^2)}, {u,-1,1,1/2}, {v,-1,1,1/2}, {w,-1,1,1/2}]``."""
    g = np.arange(-1, 1.01, 0.5)
    u, v, w = np.meshgrid(g, g, g, indexing="ij")
    return np.stack([u, 1 / (1 + u * u + v * v), 1 / (1 + u * u + w * w)], axis=-1)


def first_example() -> BSplineSolid:
    """In[34]-In[37]: the B-spline solid of the 5 x 5 x 5 points, degree 2."""
    return BSplineSolid(first_example_points(), degree=2)


def nurbs_weights() -> np.ndarray:
    """In[38]: ``w[i, j, k] = w1[i] w1[j] w1[k]`` with ``w1 = {1, 1, 0.25, 1, 1}``."""
    w1 = np.array([1, 1, 0.25, 1, 1])
    return w1[:, None, None] * w1[None, :, None] * w1[None, None, :]


def nurbs_example() -> BSplineSolid:
    """In[38]-In[42]: the first example's points with the weights of In[38]."""
    return BSplineSolid(first_example_points(), degree=2, weights=nurbs_weights())


def sample(spline, plot_points) -> np.ndarray:
    """The paper's sampling (In[19], In[30]): ``plot_points[d]`` equally spaced
    parameters over each direction's domain, evaluated on the tensor grid."""
    doms = [spline.domain] if spline._NDIR == 1 else spline.domain
    pp = [plot_points] * len(doms) if np.isscalar(plot_points) else plot_points
    return spline.evaluate_grid(*[np.linspace(lo, hi, n) for (lo, hi), n in zip(doms, pp)])


def explicit_sum(spline, params) -> np.ndarray:
    """The paper's formula itself (In[18], In[29]): the quotient of sums of
    ``h p N N N`` and ``h N N N`` over every control point, with each basis
    function from :func:`bsolid.basis`. Vectorized over ``params``; used as an
    independent reference for the tensor-product evaluator."""
    nd = spline._NDIR
    params = np.asarray(params, dtype=float).reshape(-1, nd)
    cp = spline.control_points
    h = spline.weights if spline.weights is not None else np.ones(cp.shape[:-1])
    degs = [spline.degree] if nd == 1 else spline.degree
    kn = [spline.knots] if nd == 1 else spline.knots
    vals = [
        [basis(degs[d], kn[d], i, params[:, d]) for i in range(cp.shape[d])]
        for d in range(nd)
    ]
    num = np.zeros((len(params), cp.shape[-1]))
    den = np.zeros(len(params))
    for idx in itertools.product(*[range(n) for n in cp.shape[:-1]]):
        b = h[idx] * np.prod([vals[d][idx[d]] for d in range(nd)], axis=0)
        num += b[:, None] * cp[idx]
        den += b
    return num / den[:, None]


def _examples():
    return [
        ("In[5]   2-D curve", curve_2d(), 50),
        ("In[7]   3-D curve", curve_3d(), 50),
        ("In[9]   random surface (seed 0)", random_surface(), (20, 20)),
        ("In[13]  flat ring surface", ring_surface(), RING_SURFACE_PLOT_POINTS),
        ("In[23]  spatial ring solid", ring_solid(), RING_SOLID_PLOT_POINTS),
        ("In[34]  first example, B-spline solid", first_example(), (10, 10, 10)),
        ("In[38]  NURBS solid, w1 = {1,1,0.25,1,1}", nurbs_example(), NURBS_PLOT_POINTS),
    ]


def main(argv=None) -> int:
    """Print a summary of the paper's examples (``make demo``)."""
    out = sys.stdout
    t = np.linspace(0, 3, 7)
    vals = basis(2, BASIS_KNOTS, 2, t)
    out.write("bsolid: the examples of 'Bspline solids manipulation with Mathematica'\n\n")
    out.write("In[1]   BSplineBasis[{2, {0,0,0,1,2,3,3,3}}, 2, t] at t = 0, 0.5, ..., 3:\n")
    out.write("        " + "  ".join(f"{v:.4g}" for v in vals) + "\n\n")
    rng = np.random.default_rng(1)
    for name, spl, pp in _examples():
        grid = sample(spl, pp)
        pts = grid.reshape(-1, spl.dim)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        doms = [spl.domain] if spl._NDIR == 1 else spl.domain
        params = np.stack([rng.uniform(a, b, 200) for a, b in doms], axis=-1)
        err = np.abs(spl.evaluate(params if spl._NDIR > 1 else params[:, 0]) - explicit_sum(spl, params)).max()
        box = " x ".join(f"[{a:.4g}, {b:.4g}]" for a, b in zip(lo, hi))
        out.write(f"{name}\n        {spl!r}\n")
        out.write(f"        PlotPoints {pp}: {len(pts)} points, bounding box {box}\n")
        out.write(f"        max |bsolid - paper's formula| at 200 random points: {err:.2e}\n\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
