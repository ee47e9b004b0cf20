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

    from ..splines import BSplineSolid

    class Viewer(anywidget.AnyWidget):
        """An interactive view in a notebook cell: ``bsolid.widget(obj)``.

        ``scene`` is what it shows; assigning a new scene redraws it (the
        camera stays).

        With ``edit=True`` (a solid) the cell is the editor of
        docs/edit-protocol.md: ``spline`` is the edited solid, updated after
        every edit (an ordinary :class:`~bsolid.BSplineSolid`); assigning it
        replaces the model, and ``observe(callback, names="spline")`` runs
        ``callback`` after each edit."""

        _esm = bundle()
        _data = traitlets.Bytes(b"").tag(sync=True)
        _edit = traitlets.Bool(False).tag(sync=True)
        spline = traitlets.Instance(BSplineSolid, allow_none=True)

        def __init__(self, obj, edit=False, **scene_options):
            if edit:
                from .edit import EditSession

                if not isinstance(obj, BSplineSolid):
                    raise TypeError(f"edit=True edits a BSplineSolid, got {type(obj).__name__}")
                if scene_options:
                    raise TypeError(f"the editor takes no scene options, got {sorted(scene_options)}")
                self._session = EditSession(obj)
                super().__init__(_data=self._session.blob(), _edit=True, spline=obj)
                self._scene = None
                self.on_msg(self._on_edit)
                return
            scene = _scene(obj, scene_options)
            super().__init__(_data=encode(scene))
            self._scene = scene
            self._session = None

        @traitlets.observe("spline")
        def _spline_changed(self, change):
            ses = getattr(self, "_session", None)
            if ses is None or change["new"] is ses.spline:
                return
            from .edit import EditSession

            self._session = EditSession(change["new"])
            self._data = self._session.blob()

        def _on_edit(self, _widget, msg, _buffers):
            from .edit import EditError

            seq = msg.get("seq") if isinstance(msg, dict) else None
            try:
                state = self._session.apply(msg)
            except EditError as exc:
                self.send({"type": "error", "seq": seq, "message": str(exc)})
                return
            self.send({"type": "geometry", "seq": state["seq"]}, buffers=[self._session.blob()])
            self.send(state)
            if self.spline is not self._session.spline:
                self.spline = self._session.spline

        @property
        def scene(self):
            return self._scene

        @scene.setter
        def scene(self, value):
            if self._session is not None:
                raise AttributeError("an editing widget shows its spline: assign widget.spline")
            scene = _scene(value, {})
            self._data = encode(scene)
            self._scene = scene

    return Viewer


_CLASS = None


def Viewer(obj, edit=False, **scene_options):  # noqa: N802 - the widget's class, made on first use
    """The widget of ``obj`` (a Scene, a spline or a mesh); ``edit=True``
    edits a solid."""
    global _CLASS
    if _CLASS is None:
        _CLASS = _widget_class()
    return _CLASS(obj, edit=edit, **scene_options)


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
