"""
Fig. 3: a B-spline surface
==========================

The paper's Figure 3, In[9]: ``BSplineSurface`` over the 5 x 5 net
``Table[{i, j, RandomReal[{-1, 1}]}, {i, 5}, {j, 5}]`` (here with a seeded
generator), the control points red and the net grey.
"""

import numpy as np

from bsolid import BSplineSurface, plot

rng = np.random.default_rng(0)
i, j = np.meshgrid(np.arange(1, 6), np.arange(1, 6), indexing="ij")
points = np.stack([i, j, rng.uniform(-1, 1, size=(5, 5))], axis=-1)
surface = BSplineSurface(points)  # degree 3 in both directions, clamped uniform knots
scene = plot.Scene().add(surface)
surface
