"""
Loft
====

``shapes.loft(surfaces, degree=3, params=None)``: the solid through matching
surfaces in order, interpolating them with ``degree`` in the new direction.
Every section is reproduced exactly. Here three square plates of changing
size and twist.
"""

import numpy as np

from bsolid import BSplineSurface, plot, shapes


def plate(size, angle, height):
    """A flat bilinear square of side ``size``, turned by ``angle`` about z, at ``height``."""
    c, s = np.cos(angle), np.sin(angle)
    corners = np.array([[[-1, -1], [-1, 1]], [[1, -1], [1, 1]]], dtype=float) * size / 2
    xy = corners @ np.array([[c, s], [-s, c]])
    return BSplineSurface(np.concatenate([xy, np.full((2, 2, 1), height)], axis=-1), degree=1)


sections = [plate(2.0, 0.0, 0.0), plate(1.0, 0.4, 1.5), plate(1.6, 0.8, 3.0)]

# %%
# A quadratic loft through the three plates (three sections allow degree 2).
solid = shapes.loft(sections, degree=2)
scene = plot.Scene(view_point=(2.0, -2.4, 1.4)).add(solid, color=(0.55, 0.75, 0.95))
solid
