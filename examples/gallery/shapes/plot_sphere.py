"""
Sphere
======

``shapes.sphere(radius, inner_radius, center)``: a solid ball, or a
spherical shell with ``inner_radius > 0``. u is radial, v polar from the
south to the north pole, w azimuthal (closed). The poles and the centre of a
ball are collapsed faces of the parameter box.
"""

import numpy as np

from bsolid import plot, shapes

# %%
# The unit ball with its control lattice.
ball = shapes.sphere(radius=1.0)
scene = plot.Scene().add(plot.Lattice(ball).styled(pointsize=12, linewidth=1.0)).add(ball, opacity=0.35)
ball

# %%
# A shell of radii 0.7 and 1, cut to three quarters of the azimuth
# (w in [0, 0.75]) to show its wall.
shell = shapes.sphere(radius=1.0, inner_radius=0.7).restrict(w=(0.0, 0.75))
scene = plot.Scene(boxed=False).add(shell)

# %%
# Its volume, against 3/4 of 4/3 pi (R^3 - r^3).
shell.volume(), 0.75 * 4 / 3 * np.pi * (1.0 - 0.7**3)
