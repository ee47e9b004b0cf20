"""
Cylinder
========

``shapes.cylinder(...)``: a cylinder about the z axis from z = 0 to
``height``: solid by default, hollow with ``inner_radius > 0`` (the paper's
Fig. 7: radii 1 and 2, height 2), a sector for ``angle < 2 pi``.
u is radial, v angular (closed for a full turn), w axial.
"""

import numpy as np

from bsolid import plot, shapes

# %%
# The hollow cylinder of the paper's Fig. 7, with its lattice.
hollow = shapes.cylinder(radius=2.0, height=2.0, inner_radius=1.0)
scene = plot.Scene(boxed=False).add(plot.Lattice(hollow)).add(hollow, color=(0.55, 0.75, 0.95), opacity=0.55)
hollow

# %%
# A solid cylinder sector of three quarters of a turn: the face u = 0 collapses
# onto the axis.
sector = shapes.cylinder(radius=1.0, height=3.0, inner_radius=0.0, angle=1.5 * np.pi)
scene = plot.Scene(boxed=False).add(sector)

# %%
# The volume of the sector, against 3/4 of pi r^2 h.
sector.volume(), 0.75 * np.pi * 1.0**2 * 3.0
