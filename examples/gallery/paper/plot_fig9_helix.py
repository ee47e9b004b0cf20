"""
Fig. 9: modeling a solid helix
==============================

The paper's Figure 9: a solid helix (coil radius 2, tube radius 0.5, pitch 2,
two turns). No NURBS is exactly a helix; ``bsolid.shapes.helix`` lofts exact
rational cross-sections until the solid is within ``tolerance`` of the true
helical solid.
"""

from bsolid import plot, shapes

# %%
# The helix within 1e-4 of the true solid, drawn smooth.
solid = shapes.helix(radius=2.0, tube_radius=0.5, pitch=2.0, turns=2.0, tolerance=1e-4)
scene = plot.Scene().add(solid, color=(0.55, 0.75, 0.95))
solid

# %%
# The paper's ``MakePolyhedrons`` look: every cell of a 3 x 13 x 121 sampling.
coarse = shapes.helix(tolerance=1e-3)
scene = plot.Scene(boxed=False).add(coarse, cells=True, plot_points=(3, 13, 121), edgecolor=plot.MMA_BLUE)
