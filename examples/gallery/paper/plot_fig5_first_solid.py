"""
Fig. 5: the first B-spline solid
================================

The paper's Figure 5. In[34]: the 5 x 5 x 5 control points
``Table[{u, 1/(1+u^2+v^2), 1/(1+u^2+w^2)}, {u,-1,1,1/2}, {v,-1,1,1/2}, {w,-1,1,1/2}]``
make a B-spline solid of degree 2. In[35]-In[36]: with its control lattice
(``Meshing[pts]``), yellow at opacity 0.2, ViewPoint {3, -1.6, 0.8};
In[37]: the solid alone, Boxed -> False.
"""

import numpy as np

from bsolid import BSplineSolid, plot

g = np.arange(-1, 1.01, 0.5)
u, v, w = np.meshgrid(g, g, g, indexing="ij")
points = np.stack([u, 1 / (1 + u * u + v * v), 1 / (1 + u * u + w * w)], axis=-1)
solid = BSplineSolid(points, degree=2)
view = (3.0, -1.6, 0.8)

# %%
# In[35]: the lattice (grey points; red lines along w, green along v, blue
# along u) and the translucent solid.
scene = plot.Scene(view_point=view).add(plot.Lattice(solid)).add(solid, color="yellow", opacity=0.2)
solid

# %%
# In[37]: the solid, opaque.
scene = plot.Scene(view_point=view, boxed=False).add(solid, color="yellow")
