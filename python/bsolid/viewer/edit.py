"""Editing a solid live: the model the editor's page changes
(docs/edit-protocol.md). The server of ``bsolid edit`` and the editing
widget both keep one :class:`EditSession`.

Every edit goes through the same constructors and operations as the Python
API, so the core validates every value before it touches the model: a
message that is malformed, names an index out of range or gives a NaN, an
infinity or a non-positive weight is an :class:`EditError` and changes
nothing. Undo and redo keep the previous models themselves (exact). Saving
writes the bsolid JSON atomically and refuses when the file changed on disk
since it was loaded or last saved.

>>> from bsolid import paper
>>> from bsolid.viewer.edit import EditSession
>>> ed = EditSession(paper.nurbs_example())
>>> ed.apply({"seq": 1, "op": "weight", "indices": [[2, 2, 2]], "value": 2.0})["dirty"]
True
>>> float(ed.spline.weights[2, 2, 2])
2.0
>>> ed.apply({"seq": 2, "op": "undo"})["can_redo"]
True
"""

from __future__ import annotations

import hashlib
import math
import numbers
import os

import numpy as np

from ..splines import BSplineSolid

__all__ = ["EditSession", "EditError", "OPS", "MAX_MESSAGE_BYTES", "MAX_UNDO"]

#: The largest message the editor takes (a WebSocket message above it closes the socket).
MAX_MESSAGE_BYTES = 16 << 20
#: The most undo steps kept (the oldest are dropped): the memory of a long
#: session stays bounded.
MAX_UNDO = 500
#: The operations of docs/edit-protocol.md.
OPS = ("hello", "move", "set", "weight", "insert_knot", "elevate_degree", "undo", "redo", "save", "save_as", "export_mesh")
_DIRS = ("u", "v", "w")


class EditError(ValueError):
    """An edit refused: the model is unchanged."""


def _rebuilt(s, control_points=None, weights=None):
    """A solid like ``s`` with new control points or weights, through the
    constructor (which checks every value)."""
    w = s.weights if weights is None else weights
    try:
        return BSplineSolid(s.control_points if control_points is None else control_points, degree=s.degree, knots=s.knots,
                            weights=w, closed=s.closed)
    except (ValueError, TypeError) as exc:
        raise EditError(str(exc)) from None


def _signature(path):
    with open(path, "rb") as f:
        data = f.read()
    st = os.stat(path)
    return (st.st_mtime_ns, st.st_size, hashlib.sha256(data).hexdigest())


class EditSession:
    """The model being edited: ``spline`` (a :class:`~bsolid.BSplineSolid`),
    its undo and redo steps, and the file it came from (``path``, or None for
    a solid from memory, which cannot be saved, only read back).

    Parameters
    ----------
    source : str, os.PathLike or BSplineSolid
        A bsolid JSON file, or a solid.
    item : str or int, optional
        Which solid of the file (its name or index); needed when it holds
        several solids (a lattice file of ``bsolid lattice`` edits its
        ``"lattice"``).
    mesh : str or os.PathLike, optional
        A triangle mesh (any format of :func:`bsolid.ffd.read_mesh`) embedded
        in the solid as in a free-form deformation: it follows every edit,
        and ``export_mesh`` writes it deformed.
    """

    def __init__(self, source, item=None, mesh=None):
        from .. import io

        self.path = None
        self.model = None
        self.index = 0
        if isinstance(source, BSplineSolid):
            self.spline = source
        else:
            self.path = os.path.realpath(os.fspath(source))
            self.model = io.load_model(self.path)
            self.signature = _signature(self.path)
            solids = [k for k, e in enumerate(self.model) if isinstance(e.spline, BSplineSolid)]
            if item is not None:
                hits = [k for k, e in enumerate(self.model) if e.name == item] or ([int(item)] if str(item).lstrip("-").isdigit() else [])
                if len(hits) != 1 or not 0 <= hits[0] < len(self.model):
                    raise ValueError(f"no item {item!r} in {source}: it holds {', '.join(repr(e.name) for e in self.model)}")
                if hits[0] not in solids:
                    raise ValueError(f"item {item!r} of {source} is not a solid: the editor edits solids")
                self.index = hits[0]
            elif any(e.name == "lattice" and isinstance(e.spline, BSplineSolid) for e in self.model):
                self.index = next(k for k, e in enumerate(self.model) if e.name == "lattice")
            elif len(solids) != 1:
                raise ValueError(f"{source} holds {len(solids)} solids: choose one with --item NAME"
                                 if solids else f"{source} holds no solid: the editor edits solids")
            else:
                self.index = solids[0]
            self.spline = self.model[self.index].spline
        self.mesh_path = self.mesh = self._params = self._inside = None
        self.last_written = None
        if mesh is not None:
            from .. import ffd

            if self.path is None:
                raise ValueError("an embedded mesh needs the editor of a lattice file")
            self.mesh_path = os.path.realpath(os.fspath(mesh))
            self.mesh = ffd.read_mesh(self.mesh_path)
            f = ffd.load(self.path, self.mesh.points)
            # the embedding of the undeformed lattice; edits (refinement
            # included) keep the parametrisation, so the parameters stay valid
            self._params, self._inside = f.params, f.inside
        self.undo_steps, self.redo_steps = [], []
        self.dirty = False
        self._drag = None  # the solid at the start of a drag
        self.warning = None
        self.folded = []
        self._check()

    # ----- the model -------------------------------------------------------
    @property
    def name(self):
        """The edited entry's name (None for a solid from memory)."""
        return None if self.model is None else self.model[self.index].name

    def _check(self):
        """The validity check after an edit: the folded cells, and a warning."""
        r = self.spline.validity_report()
        self.folded = r.folded
        self.warning = f"this edit folds the solid ({len(r.folded)} of {r.cells} cells)" if r.folded else None

    def _commit(self, new):
        if self._drag is not None:
            base, self._drag = self._drag, None
        else:
            base = self.spline
        self.undo_steps.append(base)
        del self.undo_steps[:-MAX_UNDO]
        self.redo_steps.clear()
        self.spline = new
        self.dirty = True
        self._check()

    def state(self, seq):
        """The state message of docs/edit-protocol.md."""
        return {"type": "state", "seq": seq, "dirty": self.dirty, "can_undo": bool(self.undo_steps), "can_redo": bool(self.redo_steps),
                "file": None if self.path is None else os.path.basename(self.path), "warning": self.warning, "folded": len(self.folded),
                "mesh": None if self.mesh_path is None else os.path.basename(self.mesh_path)}

    def deformed_mesh(self):
        """The embedded mesh deformed by the solid as it is now (points
        outside the lattice stay where they are), a TriangleMesh; None
        without a mesh."""
        if self.mesh is None:
            return None
        from ..mesh import TriangleMesh

        pts = np.array(self.mesh.points, dtype=float)
        if np.any(self._inside):
            pts[self._inside] = self.spline.evaluate(self._params[self._inside])
        return TriangleMesh(pts, self.mesh.cells)

    # ----- messages ----------------------------------------------------------
    def apply(self, msg):
        """Apply one message (a dict, parsed JSON); returns the state message.
        A refused message raises :class:`EditError` and changes nothing."""
        if not isinstance(msg, dict):
            raise EditError(f"a message must be a JSON object, got {type(msg).__name__}")
        seq = msg.get("seq")
        if not isinstance(seq, int) or isinstance(seq, bool) or seq < 0:
            raise EditError(f"seq must be a non-negative integer, got {seq!r}")
        op = msg.get("op")
        if op not in OPS:
            raise EditError(f"op must be one of {', '.join(OPS)}, got {op!r}")
        getattr(self, "_op_" + op)(msg)
        return self.state(seq)

    def _indices(self, msg, one=False):
        raw = msg.get("indices")
        shape = self.spline.control_points.shape[:-1]
        if not isinstance(raw, list) or not raw or (one and len(raw) != 1):
            raise EditError(f"indices must be a list of {'one' if one else 'at least one'} [i, j, k], got {raw!r}"[:300])
        out = []
        for n, ijk in enumerate(raw):
            if not (isinstance(ijk, list) and len(ijk) == 3 and all(isinstance(x, int) and not isinstance(x, bool) for x in ijk)):
                raise EditError(f"indices[{n}] must be three integers [i, j, k], got {ijk!r}"[:300])
            if not all(0 <= x < m for x, m in zip(ijk, shape)):
                raise EditError(f"indices[{n}] = {ijk} is out of range for a net of shape {tuple(shape)}")
            out.append(tuple(ijk))
        return tuple(np.array(out).T)

    @staticmethod
    def _vector(msg, key):
        v = msg.get(key)
        if not (isinstance(v, list) and len(v) == 3 and all(isinstance(x, numbers.Real) and not isinstance(x, bool) for x in v)):
            raise EditError(f"{key} must be three numbers [x, y, z], got {v!r}"[:300])
        if not all(math.isfinite(x) for x in v):
            raise EditError(f"{key} must be finite, got {v}")
        return np.array(v, dtype=float)

    @staticmethod
    def _direction(msg):
        d = msg.get("direction")
        if d not in _DIRS:
            raise EditError(f"direction must be 'u', 'v' or 'w', got {d!r}")
        return d

    def _op_hello(self, msg):
        pass

    def _op_move(self, msg):
        idx = self._indices(msg)
        by = self._vector(msg, "by")
        final = msg.get("final", True)
        if not isinstance(final, bool):
            raise EditError(f"final must be true or false, got {final!r}")
        base = self._drag if self._drag is not None else self.spline
        P = base.control_points.copy()
        if P.shape[-1] != 3:
            raise EditError(f"the editor moves points in 3-D; this solid's points have {P.shape[-1]} coordinates")
        P[idx] += by
        new = _rebuilt(base, control_points=P)
        self._drag = base  # the drag's start: its previews replace each other, one undo step when it ends
        if final:
            self._commit(new)
        else:
            self.spline = new

    def _op_set(self, msg):
        self._end_drag()
        idx = self._indices(msg, one=True)
        P = self.spline.control_points.copy()
        P[idx] = self._vector(msg, "position")
        self._commit(_rebuilt(self.spline, control_points=P))

    def _op_weight(self, msg):
        self._end_drag()
        idx = self._indices(msg)
        value = msg.get("value")
        if not isinstance(value, numbers.Real) or isinstance(value, bool):
            raise EditError(f"value must be a number, got {value!r}"[:300])
        s = self.spline
        W = np.ones(s.control_points.shape[:-1]) if s.weights is None else s.weights.copy()
        W[idx] = float(value)
        self._commit(_rebuilt(s, weights=W))

    def _op_insert_knot(self, msg):
        self._end_drag()
        d = self._direction(msg)
        value = msg.get("value")
        if not isinstance(value, numbers.Real) or isinstance(value, bool):
            raise EditError(f"value must be a number, got {value!r}"[:300])
        try:
            new = self.spline.insert_knot(**{d: float(value)})
        except (ValueError, TypeError) as exc:
            raise EditError(str(exc)) from None
        self._commit(new)

    def _op_elevate_degree(self, msg):
        self._end_drag()
        d = self._direction(msg)
        try:
            new = self.spline.elevate_degree(**{d: 1})
        except (ValueError, TypeError) as exc:
            raise EditError(str(exc)) from None
        self._commit(new)

    def _end_drag(self):
        """A drag left without its final message ends where it was."""
        if self._drag is not None:
            self._commit(self.spline)

    def _op_undo(self, msg):
        self._step(self.undo_steps, self.redo_steps, "undo")

    def _op_redo(self, msg):
        self._step(self.redo_steps, self.undo_steps, "redo")

    def _step(self, back, forth, what):
        """Undo or redo: the spline from the top of ``back``, the current one onto ``forth``."""
        self._end_drag()
        if not back:
            raise EditError(f"nothing to {what}")
        forth.append(self.spline)
        self.spline = back.pop()
        self.dirty = True
        self._check()

    # ----- saving -----------------------------------------------------------
    def _document(self):
        import dataclasses

        from .. import io

        entries = list(self.model.entries)
        entries[self.index] = dataclasses.replace(entries[self.index], spline=self.spline)
        return io._dumps(io.to_dict(io.Model(entries, self.model.metadata)))

    def _op_save(self, msg):
        self._end_drag()
        if self.path is None:
            raise EditError("this solid came from memory, not a file: there is nothing to save it to (use Save as in bsolid edit)")
        try:
            now = _signature(self.path)
        except OSError as exc:
            raise EditError(f"cannot read {os.path.basename(self.path)} to check it before saving: {exc.strerror or exc}") from None
        if now != self.signature:
            raise EditError(f"{os.path.basename(self.path)} changed on disk since it was loaded: Save refuses to overwrite it "
                            "(use Save as to write a new file)")
        self._write(self.path)
        self.signature = _signature(self.path)
        self.dirty = False
        self.last_written = os.path.basename(self.path)

    def _op_save_as(self, msg):
        self._end_drag()
        name = msg.get("name")
        if self.path is None:
            raise EditError("this solid came from memory: Save as needs the editor of a file")
        if not (isinstance(name, str) and name.endswith(".json") and len(name) > 5 and os.path.basename(name) == name
                and name not in (".", "..") and "\0" not in name and not name.startswith(".") and "\\" not in name):
            raise EditError(f"name must be a plain file name ending in .json (it is written beside {os.path.basename(self.path)}), "
                            f"got {name!r}"[:300])
        target = os.path.join(os.path.dirname(self.path), name)
        if os.path.lexists(target):
            raise EditError(f"{name} exists: Save as writes only a new file")
        self._write(target, new=True)
        self.path = target
        self.signature = _signature(target)
        self.dirty = False
        self.last_written = name

    def _op_export_mesh(self, msg):
        from .. import ffd

        self._end_drag()
        if self.mesh is None:
            raise EditError("no mesh is embedded: start the editor with --mesh MESH")
        name = msg.get("name")
        exts = tuple(ffd.MESH_FORMATS)
        if not (isinstance(name, str) and os.path.basename(name) == name and not name.startswith(".") and "\0" not in name
                and "\\" not in name and os.path.splitext(name)[1].lower() in exts and len(os.path.splitext(name)[0]) > 0):
            raise EditError(f"name must be a plain file name ending in {', '.join(exts)} (it is written beside "
                            f"{os.path.basename(self.path)}), got {name!r}"[:300])
        target = os.path.join(os.path.dirname(self.path), name)
        if os.path.lexists(target) or os.path.realpath(target) in (self.path, self.mesh_path):
            raise EditError(f"{name} exists: Export mesh writes only a new file")
        try:
            ffd.write_mesh(target, self.deformed_mesh())
        except ModuleNotFoundError as exc:
            raise EditError(str(exc)) from None
        self.last_written = name

    def _write(self, path, new=False):
        from .._files import atomic_write

        data = self._document()
        if new:
            # O_EXCL: never replace a file that appeared meanwhile
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            os.close(fd)
        atomic_write(path, data)

    # ----- what the page draws -------------------------------------------------
    def blob(self, *, compress=False, view_point=(1.3, -2.4, 2.0)):
        """The editor's BSV1 blob: the lattice, the solid, its folded cells
        (red) and the exact net (the manifest's ``edit``)."""
        from .. import plot
        from .geometry import Folded, encode

        scene = plot.Scene(view_point=view_point).add(plot.Lattice(self.spline), name="control net")
        # a lattice around an embedded mesh is a frame: nearly clear, so the mesh shows
        scene = scene.add(self.spline, name=self.name or "solid", opacity=0.6 if self.mesh is None else 0.12)
        if self.folded:
            scene = scene.add(Folded(self.spline, self.folded), name="folded cells")
        if self.mesh is not None:
            scene = scene.add(self.deformed_mesh(), name=os.path.basename(self.mesh_path), color=(0.36841, 0.50677, 0.70979))
        return encode(scene, compress=compress, edit=1)
