"""
Helix
=====

``shapes.helix(...)``: the paper's solid helix (Fig. 9), a disk of
``tube_radius`` turned about the z axis at distance ``radius`` while rising
``pitch`` per turn. It is lofted through exact rational sections until it is
within ``tolerance`` of the true helical solid; ``shapes.helix_fit`` returns
the largest distance measured with it.
"""

from bsolid import plot, shapes

# %%
# A hollow coil of three turns, within 1e-3.
fit = shapes.helix_fit(radius=1.5, tube_radius=0.4, inner_tube_radius=0.25, pitch=1.2, turns=3.0, tolerance=1e-3)
scene = plot.Scene().add(fit.solid, color=(0.55, 0.75, 0.95))
fit.solid, fit.deviation
