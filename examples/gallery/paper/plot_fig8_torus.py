"""
Fig. 8: modeling a solid torus
==============================

The paper's Figure 8: a solid torus as a NURBS solid (major radius 2, tube
radius 1) with its control lattice, and the torus cut open to show that it is
solid. ``bsolid.shapes.torus`` builds it from exact rational arcs.
"""

# sphinx_gallery_thumbnail_number = 2

from bsolid import plot, shapes

# %%
# The torus and its lattice: u runs radially in the tube, v around the tube,
# w around the z axis.
torus = shapes.torus(radius=2.0, tube_radius=1.0)
scene = plot.Scene().add(plot.Lattice(torus).styled(linewidth=1.2, pointsize=14)).add(torus, opacity=0.35)
torus

# %%
# The part w in [0, 3/4] of the parameter domain: three quarters of the ring,
# the cut faces showing the filled cross-section.
opened = torus.restrict(w=(0.0, 0.75))
scene = plot.Scene(boxed=False).add(opened)
