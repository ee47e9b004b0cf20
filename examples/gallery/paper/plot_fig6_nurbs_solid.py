"""
Fig. 6: a NURBS solid
=====================

The paper's Figure 6. In[38]-In[40]: the control points of In[34] with the
weights ``w[i, j, k] = w1[i] w1[j] w1[k]``, ``w1 = {1, 1, 0.25, 1, 1}``: the
low middle weight pulls the solid away from the central points. In[41]: with
its lattice, PlotPoints {30, 10, 10}; In[42]: alone, Boxed -> False.
"""

# sphinx_gallery_thumbnail_number = 2

import numpy as np

from bsolid import BSplineSolid, plot

g = np.arange(-1, 1.01, 0.5)
u, v, w = np.meshgrid(g, g, g, indexing="ij")
points = np.stack([u, 1 / (1 + u * u + v * v), 1 / (1 + u * u + w * w)], axis=-1)
w1 = np.array([1, 1, 0.25, 1, 1])
weights = w1[:, None, None] * w1[None, :, None] * w1[None, None, :]
solid = BSplineSolid(points, degree=2, weights=weights)
view = (3.0, -1.6, 0.8)

# %%
# In[41]: the lattice and the translucent NURBS solid.
scene = (plot.Scene(view_point=view)
         .add(plot.Lattice(solid))
         .add(solid, color="yellow", opacity=0.2, plot_points=(30, 10, 10)))
solid

# %%
# In[42]: the NURBS solid alone.
scene = plot.Scene(view_point=view, boxed=False).add(solid, color="yellow", plot_points=(30, 10, 10))
