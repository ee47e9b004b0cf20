"""
Torus
=====

``shapes.torus(...)``: a solid torus about the z axis (the paper's Fig. 8),
a hollow tube with ``inner_tube_radius > 0``, a part of the ring for
``angle < 2 pi``. u is radial in the tube, v around the tube, w around the z
axis.
"""

import numpy as np

from bsolid import plot, shapes

# %%
# A hollow tube bent through half a turn: the open ends show the wall.
tube = shapes.torus(radius=3.0, tube_radius=1.0, inner_tube_radius=0.6, angle=np.pi)
scene = plot.Scene().add(tube, color=(0.55, 0.75, 0.95))
tube

# %%
# The full solid torus; its volume is 2 pi^2 R r^2.
torus = shapes.torus(radius=2.0, tube_radius=1.0)
scene = plot.Scene(boxed=False).add(torus)
torus.volume(), 2 * np.pi**2 * 2.0 * 1.0**2
