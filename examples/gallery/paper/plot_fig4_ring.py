"""
Fig. 4: MakeMesh and MakePolyhedrons
====================================

The paper's Figure 4. In[13]-In[22]: a flat ring, a B-spline surface of
9 x 3 control points in the plane (degree 2, knots {0,0,0,1,...,7,7,7} and
{0,0,0,1,1,1}), sampled at PlotPoints {35, 5} and drawn as ``MakeMesh`` does;
In[23]-In[33]: the spatial ring, the same net stacked at z = 0, 1, 2, as the
``MakePolyhedrons`` of its 5 x 35 x 5 samples.
"""

import numpy as np

import bsolid
from bsolid import plot

# In[13]: the flat ring's control points; rows run around the ring.
ring = np.array([
    [[-2, 0], [-1.5, 0], [-1, 0]],
    [[-2, -2], [-1.5, -1.5], [-1, -1]],
    [[0, -2], [0, -1.5], [0, -1]],
    [[2, -2], [1.5, -1.5], [1, -1]],
    [[2, 0], [1.5, 0], [1, 0]],
    [[2, 2], [1.5, 1.5], [1, 1]],
    [[0, 2], [0, 1.5], [0, 1]],
    [[-2, 2], [-1.5, 1.5], [-1, 1]],
    [[-2, 0], [-1.5, 0], [-1, 0]],
], dtype=float)
around = [0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 7, 7]
across = [0, 0, 0, 1, 1, 1]

# %%
# In[14]-In[22]: the surface, its 35 x 5 samples (the paper's PlotPoints over
# the domain [0, 7] x [0, 1]) and ``MakeMesh`` of them, faces and edges in
# Mathematica's blue at opacity 0.3.
surface = bsolid.BSplineSurface(ring, degree=2, knots=[around, across])
grid = surface.evaluate_grid(np.linspace(0, 7, 35), np.linspace(0, 1, 5))
mesh = bsolid.make_mesh(grid)
scene = plot.Scene(boxed=False).add(mesh, color=plot.MMA_BLUE, opacity=0.3, edgecolor=plot.MMA_BLUE)
mesh

# %%
# In[23]-In[33]: the solid (axis 0 of the net runs along z) and
# ``MakePolyhedrons`` of its 5 x 35 x 5 samples, every cell drawn.
points = np.stack([np.concatenate([ring, np.full((9, 3, 1), z)], axis=-1) for z in (0.0, 1.0, 2.0)])
solid = bsolid.BSplineSolid(points, degree=2, knots=[across, around, across])
grid = solid.evaluate_grid(np.linspace(0, 1, 5), np.linspace(0, 7, 35), np.linspace(0, 1, 5))
cells = bsolid.make_polyhedrons(grid)
scene = plot.Scene(boxed=False).add(cells, cells=True, edgecolor=plot.MMA_BLUE)
cells
