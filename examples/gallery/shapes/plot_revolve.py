"""
Revolve
=======

``shapes.revolve(surface, axis_point, axis_direction, angle)``: the solid
swept by a surface turning about an axis. Each control point turns on its
own exact circle. Here a cubic surface in the xz plane (a vase's wall
profile) turns through 300 degrees about the z axis.
"""

import numpy as np

from bsolid import BSplineSurface, plot, shapes

# A 2 x 5 net in the plane y = 0: inner and outer wall, five heights.
z = np.linspace(0.0, 3.0, 5)
outer = np.array([1.0, 1.6, 0.9, 0.8, 1.3])
profile = np.stack([
    np.stack([outer - 0.15, np.zeros(5), z], axis=-1),
    np.stack([outer, np.zeros(5), z], axis=-1),
])
wall = BSplineSurface(profile, degree=(1, 3))

# %%
# The wall profile and the solid of revolution.
vase = shapes.revolve(wall, axis_point=(0, 0, 0), axis_direction=(0, 0, 1), angle=np.radians(300))
scene = plot.Scene(view_point=(2.4, -2.0, 1.2)).add(vase, color=(0.85, 0.55, 0.4))
vase
