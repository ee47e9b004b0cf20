"""G+Smo XML files: the tensor B-splines and NURBS of the G+Smo library
(Geometry + Simulation Modules), the input of its isogeometric solvers.

A ``<Geometry>`` of type ``TensorBSpline3`` / ``TensorNurbs3`` (solids),
``TensorBSpline2`` / ``TensorNurbs2`` (surfaces) or ``BSpline`` / ``Nurbs``
(curves; ``TensorBSpline1`` / ``TensorNurbs1`` are read too), with one
``<KnotVector degree=...>`` per direction, the ``<weights>`` of a NURBS and
the ``<coefs geoDim=...>``, whose rows run with the first direction fastest
(G+Smo's order, Fortran's; bsolid's nets are C order with u slowest, and
are transposed on the way). Files are written as ASCII with 17 significant
digits (every float64 round-trips), atomically; the reader also takes
splinepy's ``B64Float64`` arrays.

>>> import os, tempfile, numpy as np
>>> from bsolid import gismo, shapes
>>> path = os.path.join(tempfile.mkdtemp(), "torus.xml")
>>> gismo.write_gismo(path, [shapes.torus()])
>>> (t,) = gismo.read_gismo(path)
>>> bool(np.array_equal(t.evaluate([[0.3, 0.2, 0.7]]), shapes.torus().evaluate([[0.3, 0.2, 0.7]])))
True
"""

from __future__ import annotations

import base64
import os
import xml.etree.ElementTree as ET

import numpy as np

__all__ = ["write_gismo", "read_gismo"]


def _fmt(a):
    return " ".join(repr(float(x)) for x in np.ravel(a))


def _rows(a):
    return "\n" + "\n".join(_fmt(r) for r in a) + "\n"


def write_gismo(path, splines) -> None:
    """Write curves, surfaces and solids to a G+Smo XML file, one
    ``<Geometry id=k>`` each, in order.

    Closed directions are written with their stored (wrapped) knots and the
    wrapped net, an open spline of the same geometry (G+Smo's tensor splines
    are open).

    Raises
    ------
    TypeError
        An item that is not a bsolid spline.
    ValueError
        An empty list.
    """
    from ._files import atomic_write
    from .splines import BSplineCurve, _TensorProduct

    items = [splines] if isinstance(splines, _TensorProduct) else list(splines)
    if not items:
        raise ValueError("splines must hold at least one spline, got none")
    root = ET.Element("xml")
    for k, s in enumerate(items):
        if not isinstance(s, _TensorProduct):
            raise TypeError(f"splines[{k}] must be a BSplineCurve, BSplineSurface or BSplineSolid, got {type(s).__name__}")
        s = _opened(s)
        nd = s._NDIR
        rational = s.rational
        kind = "Nurbs" if rational else "BSpline"
        name = kind if isinstance(s, BSplineCurve) else f"Tensor{kind}{nd}"
        geo = ET.SubElement(root, "Geometry", type=name, id=str(k))
        outer = ET.SubElement(geo, "Basis", type=f"{name}Basis" if nd == 1 else f"Tensor{kind}Basis{nd}")
        if rational and nd > 1:
            inner = ET.SubElement(outer, "Basis", type=f"TensorBSplineBasis{nd}")
        elif rational:
            inner = ET.SubElement(outer, "Basis", type="BSplineBasis")
        else:
            inner = outer
        knots = [s.knots] if nd == 1 else list(s.knots)
        degree = [s.degree] if nd == 1 else list(s.degree)
        if nd == 1:
            ET.SubElement(inner, "KnotVector", degree=str(degree[0])).text = _fmt(knots[0])
        else:
            for d in range(nd):
                b = ET.SubElement(inner, "Basis", type="BSplineBasis", index=str(d))
                ET.SubElement(b, "KnotVector", degree=str(degree[d])).text = _fmt(knots[d])
        order = tuple(range(nd - 1, -1, -1))
        if rational:
            ET.SubElement(outer, "weights").text = _rows(np.transpose(np.asarray(s.weights), order).reshape(-1, 1))
        cp = np.transpose(np.asarray(s.control_points), order + (nd,)).reshape(-1, s.dim)
        ET.SubElement(geo, "coefs", geoDim=str(s.dim)).text = _rows(cp)
    ET.indent(root)
    data = b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8") + b"\n"
    atomic_write(path, data)


def _opened(s):
    """``s`` with every closed direction as the open spline of its wrapped net."""
    if not any(np.atleast_1d(s.closed)):
        return s
    from .splines import _wrap

    nd = s._NDIR
    st = s._net_state()
    if st is None:
        # the homogeneous net of a spline built from points: rebuild it from them
        cp, w = np.asarray(s.control_points), s.weights
        pts, ws = cp, (None if w is None else np.asarray(w))
        for d in range(nd):
            if np.atleast_1d(s.closed)[d]:
                p = np.atleast_1d(s.degree)[d]
                idx = np.r_[np.arange(pts.shape[d]), np.arange(p)]
                pts = np.take(pts, idx, axis=d)
                ws = None if ws is None else np.take(ws, idx, axis=d)
        knots = [s.knots] if nd == 1 else list(s.knots)
        return type(s)(pts, degree=s.degree, knots=knots if nd > 1 else knots[0], weights=ws)
    # an operation's result: its net is the wrapped one
    net = np.asarray(st["net"])
    n = [len(k) - p - 1 for k, p in zip(st["knots"], st["degree"])]
    stride = st["dim"] + (1 if st["rational"] else 0)
    h = net.reshape(*n, stride)
    w = h[..., -1] / st["weight_scale"] if st["rational"] else None
    pts = h[..., : st["dim"]] / (h[..., -1:] if st["rational"] else 1.0)
    knots = [np.asarray(k) for k in st["knots"]]
    return type(s)(pts, degree=st["degree"] if nd > 1 else st["degree"][0], knots=knots if nd > 1 else knots[0], weights=w)


def _array(node, path):
    from .io import FileFormatError

    fmt = node.get("format", "ASCII").lower()
    text = node.text or ""
    try:
        if fmt == "ascii":
            return np.array(text.split(), dtype=float)
        if fmt == "b64float64":
            return np.frombuffer(base64.b64decode(text.strip().encode("ascii")), dtype=np.float64).copy()
    except ValueError as exc:
        raise FileFormatError(f"{path}: <{node.tag}> holds something that is not a number: {exc}") from None
    raise FileFormatError(f"{path}: <{node.tag}> has format {node.get('format')!r}; bsolid reads ASCII and B64Float64")


def read_gismo(path) -> list:
    """The curves, surfaces and solids of a G+Smo XML file, in the order of
    their ``<Geometry>`` elements (other elements, such as boundary
    conditions, are skipped).

    Raises
    ------
    bsolid.io.FileFormatError
        A file that is not XML, a geometry of another type, missing or
        malformed knots or coefficients; the spline's own rules (knot counts,
        weights) give the constructor's message.
    """
    from .io import FileFormatError
    from .splines import BSplineCurve, BSplineSolid, BSplineSurface

    p = os.fspath(path)
    try:
        root = ET.parse(p).getroot()
    except ET.ParseError as exc:
        raise FileFormatError(f"{p}: not an XML file ({exc})") from None
    out = []
    for geo in root.iter("Geometry"):
        kind = geo.get("type", "")
        nd = {"BSpline": 1, "Nurbs": 1}.get(kind)
        for t in ("TensorBSpline", "TensorNurbs"):
            if kind.startswith(t) and kind[len(t):] in ("1", "2", "3"):
                nd = int(kind[len(t):])
        if nd is None:
            raise FileFormatError(f"{p}: Geometry type {kind!r} is not a tensor B-spline or NURBS (BSpline, Nurbs, TensorBSpline1-3, TensorNurbs1-3)")
        kvs = {}
        for b in geo.iter("Basis"):
            kv = b.find("KnotVector")
            if kv is not None:
                kvs[int(b.get("index", "0"))] = (int(kv.get("degree")), _array(kv, p))
        if sorted(kvs) != list(range(nd)):
            raise FileFormatError(f"{p}: Geometry {geo.get('id')} ({kind}) needs {nd} knot vector(s), got {len(kvs)}")
        coefs = geo.find("coefs")
        if coefs is None or coefs.get("geoDim") is None:
            raise FileFormatError(f"{p}: Geometry {geo.get('id')} has no <coefs geoDim=...>")
        dim = int(coefs.get("geoDim"))
        degree = [kvs[d][0] for d in range(nd)]
        knots = [kvs[d][1] for d in range(nd)]
        n = [len(k) - q - 1 for k, q in zip(knots, degree)]
        cp = _array(coefs, p)
        if cp.size != int(np.prod(n)) * dim:
            raise FileFormatError(f"{p}: Geometry {geo.get('id')}: coefs must hold {int(np.prod(n))} points of {dim} coordinates for its knots, got {cp.size} values")
        order = tuple(range(nd - 1, -1, -1))
        pts = np.transpose(cp.reshape(*n[::-1], dim), order + (nd,))
        wnode = next(iter(geo.iter("weights")), None)
        w = None
        if "Nurbs" in kind:
            if wnode is None:
                raise FileFormatError(f"{p}: Geometry {geo.get('id')} ({kind}) has no <weights>")
            wa = _array(wnode, p)
            if wa.size != int(np.prod(n)):
                raise FileFormatError(f"{p}: Geometry {geo.get('id')}: weights must hold {int(np.prod(n))} values, got {wa.size}")
            w = np.transpose(wa.reshape(n[::-1]), order)
        cls = {1: BSplineCurve, 2: BSplineSurface, 3: BSplineSolid}[nd]
        try:
            out.append(cls(np.ascontiguousarray(pts), degree=degree[0] if nd == 1 else degree,
                           knots=knots[0] if nd == 1 else knots, weights=None if w is None else np.ascontiguousarray(w)))
        except ValueError as exc:
            raise FileFormatError(f"{p}: Geometry {geo.get('id')}: {exc}") from None
    return out
