"""
A NURBS lattice pulls a region
==============================

The same box lattice with weights (``FFD.with_weights``): a control point
of large weight pulls the points near it toward itself, more sharply than
moving the point alone does. Here the middle control point of the top face
is lifted, first with unit weights (a B-spline lattice), then with weight
8 (a NURBS lattice): the bump narrows and the rest of the sheet stays
closer to where it was.
"""

import numpy as np

import bsolid
from bsolid import ffd, plot

# a flat sheet of triangles, 41 x 41 vertices
g = np.linspace(-1.0, 1.0, 41)
x, y = np.meshgrid(g, g, indexing="ij")
V = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
i, j = np.meshgrid(np.arange(40), np.arange(40), indexing="ij")
a = (i * 41 + j).ravel()
F = np.concatenate([np.column_stack([a, a + 41, a + 42]), np.column_stack([a, a + 42, a + 1])])

# the sheet is flat: the padding gives the box its thickness
lattice = ffd.FFD.around(V, shape=(5, 5, 3), degree=(3, 3, 2), padding=0.1)
lifted = lattice.moved(index=(2, 2, 2), by=(0.0, 0.0, 1.2))
view = (1.3, -2.4, 1.4)

# %%
# The B-spline lattice: the lifted point raises a wide bump.
scene = plot.Scene(view_point=view).add(plot.Lattice(lifted.lattice).styled(linewidth=1.0, pointsize=12)).add((lifted.deform(), F))

# %%
# The NURBS lattice, weight 8 on the lifted point: a narrower, taller pull.
W = np.ones(lattice.shape)
W[2, 2, 2] = 8.0
pulled = lifted.with_weights(W)
scene = plot.Scene(view_point=view).add(plot.Lattice(pulled.lattice).styled(linewidth=1.0, pointsize=12)).add((pulled.deform(), F), color=(1.0, 0.82, 0.36))
float(lifted.deform()[:, 2].max()), float(pulled.deform()[:, 2].max())
