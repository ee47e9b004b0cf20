"""
Voxels of a torus
=================

``bsolid.dask.voxelize`` marks the voxels whose centres lie inside the solid
(an inversion of the centre converges), block by block: here the paper's
solid torus on a 64 x 64 x 22 grid in blocks of 32 x 32 x 22. Only the
centres within a few voxels of the surface are tested one by one; boxes of
voxels away from it take one test each (docs/scale.md, "Voxelising"). The
voxels in front of the plane y = 0 are left out, to show the inside, and the
spline's own surface is drawn beside them.
"""

import numpy as np

import bsolid.dask as bd
from bsolid import HexMesh, plot, shapes

torus = shapes.torus()
vox = bd.voxelize(torus, shape=(64, 64, 22), chunks=(32, 32, 22))
occ = vox.occupancy.compute(scheduler="threads")

# %%
# The occupied voxels behind y = 0 as a hexahedral mesh: the corners of the
# voxel grid are shared, each voxel's eight in VTK order.
n = np.array(occ.shape)
corner = vox.origin - vox.pitch / 2
idx = np.stack(np.meshgrid(*[np.arange(k + 1) for k in n], indexing="ij"), axis=-1)
points = (corner + idx * vox.pitch).reshape(-1, 3)
i, j, k = np.nonzero(occ & (vox.origin[1] + np.arange(n[1]) * vox.pitch[1] >= 0)[None, :, None])


def node(a, b, c):
    return (a * (n[1] + 1) + b) * (n[2] + 1) + c


cells = np.stack([node(i, j, k), node(i + 1, j, k), node(i + 1, j + 1, k), node(i, j + 1, k),
                  node(i, j, k + 1), node(i + 1, j, k + 1), node(i + 1, j + 1, k + 1), node(i, j + 1, k + 1)], axis=-1)
voxels = HexMesh(points, cells)
scene = plot.Scene(view_point=(1.6, -2.6, 1.4)).add(voxels, color=(0.42, 0.62, 0.86))

# %%
# The same cut of the spline itself, for comparison: the voxels fill it to
# within one voxel.
half = torus.restrict(w=(0.0, 0.5))
scene = plot.Scene(view_point=(1.6, -2.6, 1.4)).add(half)
f"{occ.sum()} of {occ.size} voxels inside ({occ.mean():.1%}); voxel volume {occ.sum() * np.prod(vox.pitch):.3f}, exact {torus.volume():.3f}"
