"""bsolid: B-spline and NURBS solids, surfaces and curves with a fast Rust core.

>>> import bsolid
>>> solid = bsolid.BSplineSolid([[[[i, j, k] for k in range(3)] for j in range(3)] for i in range(3)])
>>> solid(0.5, 0.5, 0.5)
array([1., 1., 1.])
"""

from . import ffd, knots, shapes
from ._limits import limits, set_limits, _from_environment
from .mesh import HexMesh, QuadMesh, TriangleMesh, make_mesh, make_polyhedrons
from .io import FileFormatError, Model, PrecisionWarning, from_dict, load, load_model, save, to_dict
from .splines import BSplineCurve, BSplineSolid, BSplineSurface, basis
from .viewer import widget

__all__ = ["BSplineCurve", "BSplineSurface", "BSplineSolid", "basis", "ffd", "knots", "shapes", "HexMesh", "QuadMesh", "TriangleMesh", "make_mesh",
           "make_polyhedrons", "save", "load", "load_model", "to_dict", "from_dict", "FileFormatError", "Model", "PrecisionWarning", "limits",
           "set_limits", "widget"]
_from_environment()
__version__ = "0.1.0"
