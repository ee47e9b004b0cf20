"""
Ruled
=====

``shapes.ruled(surface_a, surface_b)``: the solid between two matching
surfaces (same degrees, knots and closedness), linear in the new direction.
Here a flat square at z = 0 and a bumped square at z = 1.
"""

import numpy as np

from bsolid import BSplineSurface, plot, shapes

x, y = np.meshgrid(np.linspace(0, 2, 4), np.linspace(0, 2, 4), indexing="ij")
bottom = BSplineSurface(np.stack([x, y, np.zeros_like(x)], axis=-1), degree=2)
bump = 1.0 + 0.6 * np.sin(np.pi * x / 2) * np.sin(np.pi * y / 2)
top = BSplineSurface(np.stack([x, y, bump], axis=-1), degree=2)

# %%
# The solid between the two surfaces: w = 0 on the bottom, w = 1 on the top.
solid = shapes.ruled(bottom, top)
scene = plot.Scene().add(solid, color=(0.55, 0.75, 0.95))
solid
