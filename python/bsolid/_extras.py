"""Optional dependencies: import them, or say which extra of bsolid installs them.

>>> from bsolid import _extras
>>> _extras.require("json").__name__
'json'
"""

from __future__ import annotations

import importlib

__all__ = ["EXTRAS", "require", "message"]

#: The extra of ``pyproject.toml`` ([project.optional-dependencies]) that installs each optional module.
EXTRAS = {"meshio": "io", "trimesh": "io", "pyvista": "vtk", "vtk": "vtk", "vtkmodules": "vtk", "aiohttp": "view", "anywidget": "jupyter",
          "dask": "dask", "distributed": "dask", "zarr": "dask"}


def message(module, extra=None, what=None) -> str:
    """The one line that says ``what`` needs ``module`` and how to install it."""
    extra = extra or EXTRAS.get(module.split(".")[0])
    how = f"pip install bsolid[{extra}]" if extra else f"pip install {module}"
    return f"{what or 'this'} needs {module}: {how}"


def require(module, extra=None, what=None):
    """Import and return ``module``; if it is not installed, raise a
    ``ModuleNotFoundError`` whose message names the extra that installs it.

    Parameters
    ----------
    module : str
        The module to import, such as ``"pyvista"``.
    extra : str, optional
        The extra of bsolid that installs it (default from :data:`EXTRAS`).
    what : str, optional
        What needs it, for the message (``"to_pyvista()"``).

    Raises
    ------
    ModuleNotFoundError
        ``"to_pyvista() needs pyvista: pip install bsolid[vtk]"``, with ``name``
        set to ``module``.
    """
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        msg = message(module, extra, what)
        if exc.name and exc.name.split(".")[0] != module.split(".")[0]:
            msg += f" ({exc.name}, which it uses, is missing)"
        raise ModuleNotFoundError(msg, name=module) from None
