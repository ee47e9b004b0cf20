"""
Sweep
=====

``shapes.sweep(section, path, sections=None)``: a section surface moved
along a curve in rotation-minimising frames (the section's x, y, z map to the
path's normal, binormal and tangent) and lofted cubically. Exact at the
copies, an approximation between them. Here a square section along a
cubic space curve.
"""

import numpy as np

from bsolid import BSplineCurve, BSplineSurface, plot, shapes

corners = np.array([[[-1, -1, 0], [-1, 1, 0]], [[1, -1, 0], [1, 1, 0]]], dtype=float) * 0.3
square = BSplineSurface(corners, degree=1)
path = BSplineCurve([[0, 0, 0], [2, 0, 1], [3, 2, 2], [1, 3, 3], [0, 2, 4]])

# %%
# The swept solid and its path.
solid = shapes.sweep(square, path)
scene = plot.Scene().add(solid, color=(0.85, 0.55, 0.4)).add(path, polygon=False)
solid
