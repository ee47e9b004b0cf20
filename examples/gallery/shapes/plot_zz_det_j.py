"""
Colour by det J
===============

``Scene.add(solid, field="det_J")`` colours the boundary by the Jacobian
determinant, with a colour bar; any function of the points works too
(``field=f``, ``f(points (N, 3)) -> (N,)``). On the left half of the torus
det J grows with the distance from the axis; the paper's NURBS solid (In[38])
folds, and det J takes both signs on its faces.
"""

import numpy as np

from bsolid import paper, plot, shapes

half = shapes.torus().restrict(w=(0.0, 0.5))
scene = plot.Scene(view_point=(1.6, -2.6, 1.4)).add(half, field="det_J")

# %%
# The NURBS example of the paper: where det J changes sign the solid folds
# (``validity_report()`` names the cells).
nurbs = paper.nurbs_example()
scene = plot.Scene().add(nurbs, field="det_J", colormap="coolwarm", plot_points=40)
nurbs.validity_report().status

# %%
# A field of the points: the height, on the hollow cylinder of Fig. 7.
cyl = shapes.cylinder(inner_radius=1.0)
scene = plot.Scene().add(cyl, field=lambda p: p[:, 2], colormap="cividis")
float(np.ptp(cyl.evaluate_grid([0.0, 1.0], [0.0], [0.0, 1.0])[..., 2]))
