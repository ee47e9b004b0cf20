"""
Extrude
=======

``shapes.extrude(surface, vector)``: the solid swept by a surface moved
along ``vector``; the new last direction is linear. Here a quarter annulus
in the plane, made as a surface of revolution of a line segment, is extruded
along a slanted vector.
"""

import numpy as np

from bsolid import BSplineCurve, plot, shapes

# %%
# The section: a segment from x = 1 to x = 2 revolved a quarter turn about z.
segment = BSplineCurve([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]], degree=1)
section = shapes.revolve(segment, angle=np.pi / 2)
solid = shapes.extrude(section, vector=(0.5, 0.0, 2.0))
scene = plot.Scene().add(plot.Lattice(solid)).add(solid, opacity=0.6)
solid
