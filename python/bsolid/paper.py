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
    "hollow_cylinder_step",
    "figures",
    "FIGURES",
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


#: Figures 1-9 of the paper: (file name, caption, code). The code is what runs:
#: each snippet builds ``scene`` (a :class:`bsolid.plot.Scene`) or ``fig`` (a
#: matplotlib Figure) from the paper's own data, options and view points.
FIGURES = [
    ("fig1a", "Fig. 1 (left). In[1]: BSplineBasis[{2, U}, 2, u], U = {0,0,0,1,2,3,3,3}.",
     "fig = plot.plot_basis(2, paper.BASIS_KNOTS, 2)"),
    ("fig1b", "Fig. 1 (right). In[3]: the tensor product BSplineBasis[{2,U},2,u] BSplineBasis[{2,V},2,v].",
     "fig = plot.plot_tensor_basis(2, paper.BASIS_KNOTS, 2)"),
    ("fig2a", "Fig. 2 (left). In[5]: a B-spline curve in R^2 with its control polygon (green) and points (red).",
     "scene = plot.Scene(boxed=False).add(paper.curve_2d())"),
    ("fig2b", "Fig. 2 (right). In[7]: a B-spline curve in R^3 with its control polygon and points.",
     "scene = plot.Scene().add(paper.curve_3d())"),
    ("fig3", "Fig. 3. In[9]: a B-spline surface over a 5 x 5 net of random heights (seed 0), control points red, net grey.",
     "scene = plot.Scene().add(paper.random_surface(seed=0))"),
    ("fig4a", "Fig. 4 (left). In[13]-In[22]: the flat ring, MakeMesh of the 35 x 5 samples, edges and faces RGBColor[0.368,0.507,0.710], opacity 0.3.",
     "mesh = bsolid.make_mesh(paper.sample(paper.ring_surface(), paper.RING_SURFACE_PLOT_POINTS))\n"
     "scene = plot.Scene(boxed=False).add(mesh, color=plot.MMA_BLUE, opacity=0.3, edgecolor=plot.MMA_BLUE)"),
    ("fig4b", "Fig. 4 (right). In[23]-In[33]: the spatial ring solid, MakePolyhedrons of the 5 x 35 x 5 samples, Boxed -> False.",
     "cells = bsolid.make_polyhedrons(paper.sample(paper.ring_solid(), paper.RING_SOLID_PLOT_POINTS))\n"
     "scene = plot.Scene(boxed=False).add(cells, cells=True, edgecolor=plot.MMA_BLUE)"),
    ("fig5a", "Fig. 5 (left). In[35]: the B-spline solid of In[34] (degree 2) with Meshing[pts], Yellow, Opacity[0.2], ViewPoint {3, -1.6, 0.8}.",
     "solid = paper.first_example()\n"
     "scene = plot.Scene(view_point=paper.VIEW_POINT).add(plot.Lattice(solid)).add(solid, color='yellow', opacity=0.2)"),
    ("fig5b", "Fig. 5 (right). In[37]: the same solid, Yellow, Boxed -> False.",
     "scene = plot.Scene(view_point=paper.VIEW_POINT, boxed=False).add(paper.first_example(), color='yellow')"),
    ("fig6a", "Fig. 6 (left). In[41]: the NURBS solid, SplineWeights w1 = {1,1,0.25,1,1} in each direction, PlotPoints {30,10,10}, with its lattice.",
     "solid = paper.nurbs_example()\n"
     "scene = plot.Scene(view_point=paper.VIEW_POINT).add(plot.Lattice(solid)).add(solid, color='yellow', opacity=0.2, plot_points=paper.NURBS_PLOT_POINTS)"),
    ("fig6b", "Fig. 6 (right). In[42]: the NURBS solid alone, Boxed -> False.",
     "scene = plot.Scene(view_point=paper.VIEW_POINT, boxed=False).add(paper.nurbs_example(), color='yellow', plot_points=paper.NURBS_PLOT_POINTS)"),
    ("fig7a", "Fig. 7 (1/4). Modeling a hollow cylinder: the ring net of In[23] with its knots {0,0,0,1,...,7,7,7} and unit weights.",
     "scene = plot.Scene(boxed=False).add(paper.hollow_cylinder_step(1), color=(0.55, 0.75, 0.95))"),
    ("fig7b", "Fig. 7 (2/4). Double knots {0,0,0,1,1,2,2,3,3,4,4,4} around the ring, unit weights: each quarter is a parabolic arc.",
     "scene = plot.Scene(boxed=False).add(paper.hollow_cylinder_step(2), color=(0.55, 0.75, 0.95))"),
    ("fig7c", "Fig. 7 (3/4). The paper's knots with the circle weights {1, sqrt(2)/2, 1, ...}.",
     "scene = plot.Scene(boxed=False).add(paper.hollow_cylinder_step(3), color=(0.55, 0.75, 0.95))"),
    ("fig7d", "Fig. 7 (4/4). Double knots and circle weights: the exact hollow cylinder (radii 1 and 2, height 2), with its lattice.",
     "solid = paper.hollow_cylinder_step(4)\n"
     "scene = plot.Scene(boxed=False).add(plot.Lattice(solid)).add(solid, color=(0.55, 0.75, 0.95), opacity=0.55)"),
    ("fig8a", "Fig. 8 (left). Modeling a solid torus with a NURBS solid (major radius 2, tube radius 1), with its control lattice.",
     "solid = bsolid.shapes.torus()\n"
     "scene = plot.Scene().add(plot.Lattice(solid).styled(linewidth=1.2, pointsize=14)).add(solid, opacity=0.35)"),
    ("fig8b", "Fig. 8 (right). The solid torus cut open: the part w in [0, 3/4], showing the solid interior.",
     "solid = bsolid.shapes.torus().restrict(w=(0.0, 0.75))\n"
     "scene = plot.Scene(boxed=False).add(solid)"),
    ("fig9a", "Fig. 9 (left). Modeling a solid helix (coil radius 2, tube radius 0.5, pitch 2, two turns), within 1e-4 of the true helix.",
     "solid = bsolid.shapes.helix(tolerance=1e-4)\n"
     "scene = plot.Scene().add(solid, color=(0.55, 0.75, 0.95))"),
    ("fig9b", "Fig. 9 (right). The solid helix as hexahedral cells, the paper's MakePolyhedrons look.",
     "solid = bsolid.shapes.helix(tolerance=1e-3)\n"
     "scene = plot.Scene(boxed=False).add(solid, cells=True, plot_points=(3, 13, 121), edgecolor=plot.MMA_BLUE)"),
]


def hollow_cylinder_step(step: int) -> BSplineSolid:
    """The paper's Fig. 7, adjusting In[23]'s ring solid into a hollow cylinder:
    1 the ring as given; 2 double knots around the ring; 3 the circle weights
    with the ring's knots; 4 both, the exact hollow cylinder."""
    s = ring_solid()
    double = [0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4]
    circle = np.array([1, np.sqrt(0.5)] * 4 + [1])
    knots = list(RING_SOLID_KNOTS)
    w = None
    if step in (2, 4):
        knots[1] = double
    if step in (3, 4):
        w = np.broadcast_to(circle[None, :, None], s.shape).copy()
    if step not in (1, 2, 3, 4):
        raise ValueError(f"step must be 1, 2, 3 or 4, got {step}")
    return BSplineSolid(s.control_points, degree=2, knots=knots, weights=w)


def figure(name):
    """What Figure ``name`` of :data:`FIGURES` draws (``"fig5a"``...): a
    :class:`bsolid.plot.Scene`, or a matplotlib Figure for the basis plots
    (Fig. 1), made by running the figure's code."""
    import bsolid

    from . import plot

    codes = {n: code for n, _, code in FIGURES}
    if name not in codes:
        raise ValueError(f"no figure {name!r}: the figures are {', '.join(codes)}")
    ns = {"bsolid": bsolid, "np": np, "plot": plot, "paper": sys.modules[__name__]}
    exec(codes[name], ns)  # the gallery shows exactly this code
    return ns["scene"] if "scene" in ns else ns["fig"]


def figures(out_dir, fmt="png", progress=None, interactive=True):
    """Write Figures 1-9 of the paper to ``out_dir`` (as ``fmt``: png, svg or
    pdf) and an ``index.html`` gallery with each caption and the code that
    made it; with ``interactive`` also each scene as a self-contained
    ``.html`` view (turn, cut and look into it in a browser). Returns the
    list of files written."""
    import html
    import os

    from ._files import atomic_write, save_figure
    from .plot import Scene

    os.makedirs(out_dir, exist_ok=True)
    written = []
    entries = []
    for k, (name, caption, code) in enumerate(FIGURES):
        if progress:
            progress(k, len(FIGURES), name)
        what = figure(name)
        path = os.path.join(out_dir, f"{name}.{fmt}")
        live = None
        if isinstance(what, Scene):
            what.save(path)
            if interactive:
                live = what.save(os.path.join(out_dir, f"{name}.html"))
                written.append(live)
        else:
            save_figure(what, path)
        written.append(path)
        entries.append((name, caption, code, live is not None))
    if progress:
        progress(len(FIGURES), len(FIGURES), "index.html")
    rows = "\n".join(
        f'<figure><img src="{n}.{fmt}" alt="{html.escape(c)}"><figcaption>{html.escape(c)}'
        + (f' <a href="{n}.html">Interactive view</a>' if live else "")
        + f"<pre><code>{html.escape(code)}</code></pre></figcaption></figure>"
        for n, c, code, live in entries
    )
    page = f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>bsolid: the figures of the paper</title>
<style>body{{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em}}
.grid{{display:grid;grid-template-columns:repeat(auto-fill,minmax(340px,1fr));gap:1.5em}}
figure{{margin:0}} img{{width:100%;border:1px solid #ddd}} pre{{background:#f6f6f6;padding:.5em;overflow-x:auto;font-size:12px}}
figcaption{{font-size:14px}}</style></head><body>
<h1>"Bspline solids manipulation with Mathematica", Figures 1-9, made with bsolid</h1>
<p>Each picture is made by the code under it (with <code>import bsolid, numpy as np; from bsolid import plot, paper</code>).</p>
<div class="grid">
{rows}
</div></body></html>
"""
    index = os.path.join(out_dir, "index.html")
    atomic_write(index, page.encode())
    written.append(index)
    return written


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

