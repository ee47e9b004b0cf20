"""
Box
===

``shapes.box(size, origin)``: an axis-aligned box with a corner at
``origin``, trilinear, with u, v, w along x, y, z.
"""

from bsolid import plot, shapes

box = shapes.box(size=(2.0, 1.0, 0.5), origin=(0.0, 0.0, 0.0))
box

# %%
# The box and its control lattice of 2 x 2 x 2 points.
scene = plot.Scene().add(plot.Lattice(box)).add(box, opacity=0.4)

# %%
# The volume is exact: 2 x 1 x 0.5.
box.volume()
