"""
Fig. 2: B-spline curves
=======================

The paper's Figure 2: ``BSplineCurve[pts]`` with Mathematica's default
degree 3, in the plane (In[5]) and in space (In[7]), drawn with the control
polygon (green) and the control points (red).
"""

from bsolid import BSplineCurve, plot

# %%
# In[5]: six points in the plane. A planar scene is drawn in 2-D.
curve_2d = BSplineCurve([[0, 0], [1, 1], [2, -1], [3, 0], [4, -2], [5, 1]])
scene = plot.Scene(boxed=False).add(curve_2d)
curve_2d

# %%
# In[7]: five points in space.
curve_3d = BSplineCurve([[0, 0, 0], [1, 1, 1], [2, -1, 1], [3, 0, 2], [4, 1, 1]])
scene = plot.Scene().add(curve_3d)
