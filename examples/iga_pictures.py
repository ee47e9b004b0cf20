"""The pictures of docs/iga.md: the exact hollow cylinder and torus written as
VTK Bézier cells and drawn by pyvista, linearly (nonlinear subdivision 0: the
cells' corners only) and curved (subdivision 4).

Needs ``pip install bsolid[vtk]``; run ``python examples/iga_pictures.py [OUT_DIR]``
(default docs/img).
"""

import os
import sys
import tempfile

import pyvista as pv

from bsolid import iga, shapes


def main(out_dir="docs/img"):
    os.makedirs(out_dir, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for name, s in [("iga_hollow_cylinder", shapes.cylinder(2.0, inner_radius=1.0)), ("iga_torus", shapes.torus())]:
            path = os.path.join(tmp, f"{name}.vtu")
            iga.write_vtk_bezier(path, s)
            grid = pv.read(path)
            p = pv.Plotter(off_screen=True, shape=(1, 2), window_size=(900, 420))
            for col, level in enumerate((0, 4)):
                p.subplot(0, col)
                surf = grid.extract_surface(algorithm="dataset_surface", nonlinear_subdivision=level)
                p.add_mesh(surf, color=(1.0, 0.82, 0.36), smooth_shading=level > 0, show_edges=level == 0)
                p.add_text(f"{grid.n_cells} Bézier cells, nonlinear subdivision {level}", font_size=9)
                p.camera_position = "iso"
            p.screenshot(os.path.join(out_dir, f"{name}.png"))
            print(f"wrote {os.path.join(out_dir, name)}.png")


if __name__ == "__main__":
    main(*sys.argv[1:])
