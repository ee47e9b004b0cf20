"""The notebook widget: the viewer's front-end as an anywidget (extra
``bsolid[jupyter]``), and the ``_repr_mimebundle_`` of splines, meshes and
scenes: the widget where a kernel runs it, the still picture (PNG) for
every other front-end (nbconvert, GitHub, a notebook without the extra)."""

from __future__ import annotations

import io

from .._extras import require
from .geometry import encode

__all__ = ["Viewer", "mimebundle", "png"]


def _scene(obj, scene_options):
    from ..plot import Scene

    if isinstance(obj, Scene):
        if scene_options:
            raise TypeError(f"scene options {sorted(scene_options)} are for a single item; a Scene has its own")
        return obj
    return Scene(**scene_options).add(obj)


def _widget_class():
    anywidget = require("anywidget", "jupyter", "bsolid.widget")
    traitlets = require("traitlets", "jupyter", "bsolid.widget")
    from . import bundle

    class Viewer(anywidget.AnyWidget):
        """An interactive view in a notebook cell: ``bsolid.widget(obj)``.

        ``scene`` is what it shows; assigning a new scene redraws it (the
        camera stays)."""

        _esm = bundle()
        _data = traitlets.Bytes(b"").tag(sync=True)

        def __init__(self, obj, **scene_options):
            scene = _scene(obj, scene_options)
            super().__init__(_data=encode(scene))
            self._scene = scene

        @property
        def scene(self):
            return self._scene

        @scene.setter
        def scene(self, value):
            scene = _scene(value, {})
            self._data = encode(scene)
            self._scene = scene

    return Viewer


_CLASS = None


def Viewer(obj, **scene_options):  # noqa: N802 - the widget's class, made on first use
    """The widget of ``obj`` (a Scene, a spline or a mesh)."""
    global _CLASS
    if _CLASS is None:
        _CLASS = _widget_class()
    return _CLASS(obj, **scene_options)


def png(obj) -> bytes:
    """The still picture of ``obj`` (matplotlib), as PNG bytes."""
    fig = _scene(obj, {}).figure()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=fig.dpi, metadata={"Software": None})
    return buf.getvalue()


def _in_kernel() -> bool:
    try:
        from IPython import get_ipython
    except ImportError:
        return False
    ip = get_ipython()
    return ip is not None and getattr(ip, "kernel", None) is not None


def mimebundle(obj, include=None, exclude=None):
    """What a notebook shows for ``obj``: the text, the PNG, and the widget
    when a kernel with anywidget runs (front-ends that cannot run it show
    the PNG)."""
    data = {"text/plain": repr(obj), "image/png": png(obj)}
    if _in_kernel():
        try:
            w = Viewer(obj)
        except (ModuleNotFoundError, RuntimeError):
            return data
        wb = w._repr_mimebundle_(include=include, exclude=exclude)
        if isinstance(wb, tuple):
            wb = wb[0]
        data.update({k: v for k, v in (wb or {}).items() if k != "text/plain"})
    return data
