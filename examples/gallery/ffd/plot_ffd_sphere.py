"""
Bend and twist a sphere
=======================

trimesh's icosphere in a 5 x 5 x 5 cubic box lattice
(``ffd.FFD.around``): the box's parametrisation is affine, so the vertices
are embedded exactly and without iteration. Bending lifts the control
points by the square of their distance from the middle plane; twisting
turns each w-layer of the lattice about the z axis by an angle that grows
with its height (a quarter turn from bottom to top). Each step returns a new FFD; the triangles and the vertex
order of the mesh stay as they were.
"""

import numpy as np
import trimesh

import bsolid
from bsolid import ffd, plot

sphere = trimesh.creation.icosphere(subdivisions=4)
lattice = ffd.FFD.around(sphere.vertices, shape=5, degree=3, padding=0.05)
view = (1.6, -2.4, 1.2)

# %%
# The undeformed lattice (blue along u, green along v, red along w) maps
# every vertex to itself.
scene = plot.Scene(view_point=view).add(plot.Lattice(lattice.lattice).styled(linewidth=1.2, pointsize=14)).add(sphere, opacity=0.6)
lattice

# %%
# Bend: each control point up by ``0.6 x^2`` (its x from the box's centre).
P = np.array(lattice.control_points)
P[..., 2] += 0.6 * P[..., 0] ** 2
bent = lattice.with_control_points(P)

# %%
# Twist: each w-layer turned about the z axis by an angle proportional to
# its height in the box, 90 degrees from the bottom layer to the top one.
lo, hi = lattice.box
for k in range(bent.shape[2]):
    a = np.radians(90 * (lattice.reference.control_points[0, 0, k, 2] - lo[2]) / (hi[2] - lo[2]))
    R = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    layer = np.array(bent.control_points[:, :, k])
    bent = bent.moved(layer=("w", k), by=layer @ R.T - layer)

mesh = bsolid.TriangleMesh(bent.deform(), sphere.faces)
scene = plot.Scene(view_point=view).add(plot.Lattice(bent.lattice).styled(linewidth=1.2, pointsize=14)).add(mesh, color=(1.0, 0.82, 0.36))
round(bsolid.TriangleMesh(sphere.vertices, sphere.faces).volume(), 6), round(mesh.volume(), 6)

# %%
# The normals move with the exact Jacobian of the deformation (not from
# the faces): here those of the unit sphere, ``n = x``, drawn as short lines.
normals = bent.deform_normals(sphere.vertices)
tips = [np.array([p, p + 0.15 * n]) for p, n in zip(mesh.points[::10], normals[::10])]
scene = plot.Scene(view_point=view, boxed=False).add(mesh, color=(1.0, 0.82, 0.36)).add(plot.Lines(tips, color="0.2", linewidth=0.6))
