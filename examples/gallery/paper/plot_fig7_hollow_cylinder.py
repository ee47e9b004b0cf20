"""
Fig. 7: modeling a hollow cylinder
==================================

The paper's Figure 7 adjusts the ring solid of In[23] step by step until it
is an exact hollow cylinder (radii 1 and 2, height 2): first as given (knots
{0,0,0,1,...,7,7,7} around the ring, unit weights), then with double knots
{0,0,0,1,1,2,2,3,3,4,4,4}, then with the circle weights {1, sqrt(2)/2, 1, ...},
then both. The last is what ``bsolid.shapes.cylinder(2.0, inner_radius=1.0)`` builds.
"""

# sphinx_gallery_thumbnail_number = 4

import numpy as np

from bsolid import BSplineSolid, paper, plot

# the ring solid of In[23] (Fig. 4's flat ring lifted to three layers, z = 0, 1, 2)
points = paper.ring_solid().control_points
across = [0, 0, 0, 1, 1, 1]
single = [0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 7, 7]
double = [0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4]
circle = np.array([1, np.sqrt(0.5)] * 4 + [1])
weights = np.broadcast_to(circle[None, :, None], (3, 9, 3))
blue = (0.55, 0.75, 0.95)

# %%
# Step 1: the ring as given; its outline is a rounded square.
step1 = BSplineSolid(points, degree=2, knots=[across, single, across])
scene = plot.Scene(boxed=False).add(step1, color=blue)

# %%
# Step 2: double knots around the ring: each quarter is a parabolic arc.
step2 = BSplineSolid(points, degree=2, knots=[across, double, across])
scene = plot.Scene(boxed=False).add(step2, color=blue)

# %%
# Step 3: the circle weights with the ring's own knots.
step3 = BSplineSolid(points, degree=2, knots=[across, single, across], weights=weights)
scene = plot.Scene(boxed=False).add(step3, color=blue)

# %%
# Step 4: double knots and circle weights: each quarter is an exact circular
# arc. The outer wall sits at radius 2 to rounding.
step4 = BSplineSolid(points, degree=2, knots=[across, double, across], weights=weights)
scene = plot.Scene(boxed=False).add(plot.Lattice(step4)).add(step4, color=blue, opacity=0.55)
p = step4(0.5, np.linspace(0, 4, 9), 0.0)
np.hypot(p[:, 0], p[:, 1])
