"""Files: bsolid's own JSON format, the peers' formats (geomdl JSON,
splinepy JSON), and meshes out through meshio (VTU, VTK, STL, OBJ, PLY, OFF)
and trimesh (glTF / GLB).

Every write is atomic (a temporary file in the same folder, fsync, rename),
so a failed save leaves the old file intact. Every float64 comes back bit for
bit; knots are stored as given. A bad file raises :class:`FileFormatError`
(a ``ValueError``) whose message names the place in the file and the rule;
a loader raises nothing else.

>>> import bsolid, tempfile, os
>>> from bsolid import shapes
>>> path = os.path.join(tempfile.mkdtemp(), "torus.json")
>>> bsolid.save(path, shapes.torus(), name="torus")
>>> bsolid.load(path) == shapes.torus()
True
"""

from __future__ import annotations

import contextlib
import json
import math
import os

import numpy as np

from ._files import atomic_write
from .splines import BSplineCurve, BSplineSolid, BSplineSurface

__all__ = [
    "FORMAT_VERSION", "FileFormatError", "Entry", "to_dict", "from_dict", "save", "load", "load_model",
    "read_geomdl", "write_geomdl", "read_splinepy", "write_splinepy", "export_mesh", "read_any",
]

FORMAT_VERSION = 1
#: Files larger than this are refused before they are read.
MAX_FILE_BYTES = 1 << 30
#: At most this many numbers in one file.
MAX_NUMBERS = 50_000_000
KINDS = {"curve": BSplineCurve, "surface": BSplineSurface, "solid": BSplineSolid}
NDIR_KIND = {1: "curve", 2: "surface", 3: "solid"}


class FileFormatError(ValueError):
    """A file that cannot be read: the message names the place and the rule."""


class Entry:
    """One spline of a model file: ``name``, ``spline``, ``metadata``."""

    __slots__ = ("name", "spline", "metadata")

    def __init__(self, name, spline, metadata=None):
        self.name = name
        self.spline = spline
        self.metadata = dict(metadata or {})

    def __repr__(self):
        return f"Entry(name={self.name!r}, spline={self.spline!r})"


# ----- writing ---------------------------------------------------------------


def _spline_dict(s, name=None, metadata=None):
    nd = s._NDIR
    deg = [s.degree] if nd == 1 else list(s.degree)
    kn = [s.knots] if nd == 1 else list(s.knots)
    cl = [s.closed] if nd == 1 else list(s.closed)
    d = {
        "kind": NDIR_KIND[nd],
        "name": name,
        "degree": [int(x) for x in deg],
        "closed": [bool(x) for x in cl],
        "knots": [np.asarray(k).tolist() for k in kn],
        "control_points": np.asarray(s.control_points).tolist(),
        "weights": None if s.weights is None else np.asarray(s.weights).tolist(),
        "metadata": dict(metadata or {}),
    }
    return d


def _entries(obj):
    if isinstance(obj, (BSplineCurve, BSplineSurface, BSplineSolid)):
        return [Entry(None, obj)]
    if isinstance(obj, Entry):
        return [obj]
    if isinstance(obj, dict):
        return [Entry(k, v) for k, v in obj.items()]
    items = list(obj)
    out = []
    for i, it in enumerate(items):
        if isinstance(it, Entry):
            out.append(it)
        elif isinstance(it, (BSplineCurve, BSplineSurface, BSplineSolid)):
            out.append(Entry(None, it))
        else:
            raise TypeError(f"obj[{i}] must be a spline or an Entry, got {type(it).__name__}")
    return out


def to_dict(obj, name=None, metadata=None) -> dict:
    """The file's JSON document for a spline, a list of splines, a ``{name: spline}``
    dict or a list of :class:`Entry` (a model)."""
    entries = _entries(obj)
    if name is not None and len(entries) == 1:
        entries[0].name = name
    for i, e in enumerate(entries):
        if not isinstance(e.spline, (BSplineCurve, BSplineSurface, BSplineSolid)):
            raise TypeError(f"items[{i}] must be a BSplineCurve, BSplineSurface or BSplineSolid, got {type(e.spline).__name__}")
        if e.name is not None and not isinstance(e.name, str):
            raise TypeError(f"items[{i}].name must be a string, got {type(e.name).__name__}")
    return {
        "format": "bsolid",
        "version": FORMAT_VERSION,
        "metadata": dict(metadata or {}),
        "items": [_spline_dict(e.spline, e.name, e.metadata) for e in entries],
    }


def _dumps(doc) -> bytes:
    try:
        return json.dumps(doc, allow_nan=False, indent=1).encode()
    except ValueError as exc:  # NaN or infinity in metadata
        raise ValueError(f"metadata must hold finite numbers only (NaN and infinity are never written): {exc}") from None
    except TypeError as exc:
        raise TypeError(f"metadata must be JSON data (dicts, lists, strings, numbers, booleans, None): {exc}") from None


def save(path, obj, name=None, metadata=None) -> None:
    """Write ``obj`` (a spline, a list, a ``{name: spline}`` dict or entries) as
    bsolid JSON, atomically. ``name`` names a single spline; ``metadata`` is the
    file's (per-spline metadata travels in an :class:`Entry`). Floats are
    written with 17 significant digits (Python's repr), so they read back bit
    for bit."""
    atomic_write(path, _dumps(to_dict(obj, name=name, metadata=metadata)))


# ----- reading ---------------------------------------------------------------


def _no_duplicates(pairs):
    d = {}
    for k, v in pairs:
        if k in d:
            raise FileFormatError(f"duplicate key {k!r} in a JSON object")
        d[k] = v
    return d


def _reject_constant(token):
    raise FileFormatError(f"{token} is not a number: NaN and infinity are not allowed in bsolid files")


def _float(text):
    x = float(text)
    if not math.isfinite(x):
        raise FileFormatError(f"the number {text} overflows float64")
    return x


def _parse_json(data: bytes, what: str):
    if len(data) > MAX_FILE_BYTES:
        raise FileFormatError(f"{what}: the file has {len(data)} bytes, more than the limit of {MAX_FILE_BYTES}")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise FileFormatError(f"{what}: not UTF-8 text (byte {exc.start})") from None
    try:
        return json.loads(text, object_pairs_hook=_no_duplicates, parse_constant=_reject_constant, parse_float=_float)
    except FileFormatError as exc:
        raise FileFormatError(f"{what}: {exc}") from None
    except json.JSONDecodeError as exc:
        hint = " (the file is truncated)" if exc.pos >= len(text.rstrip()) else ""
        raise FileFormatError(f"{what}: malformed JSON at line {exc.lineno} column {exc.colno}: {exc.msg}{hint}") from None
    except RecursionError:
        raise FileFormatError(f"{what}: JSON nested too deeply") from None
    except ValueError as exc:  # e.g. an integer with too many digits
        raise FileFormatError(f"{what}: {exc}") from None


def _read_bytes(path):
    try:
        size = os.path.getsize(path)
        if size > MAX_FILE_BYTES:
            raise FileFormatError(f"{path}: the file has {size} bytes, more than the limit of {MAX_FILE_BYTES}")
        with open(path, "rb") as fh:
            return fh.read()
    except FileFormatError:
        raise
    except OSError as exc:
        raise FileFormatError(f"{path}: cannot be read: {exc.strerror or exc}") from None


class _Counter:
    def __init__(self):
        self.n = 0

    def add(self, k, where):
        self.n += k
        if self.n > MAX_NUMBERS:
            raise FileFormatError(f"{where}: more than {MAX_NUMBERS} numbers in one file")


def _number(x, where):
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise FileFormatError(f"{where} must be a number, got {_kind(x)}")
    try:
        v = float(x)
    except OverflowError:
        raise FileFormatError(f"{where}: the integer overflows float64") from None
    if not math.isfinite(v):
        raise FileFormatError(f"{where}: the number overflows float64")
    return v


def _kind(x):
    return {dict: "an object", list: "an array", str: "a string", bool: "a boolean", type(None): "null"}.get(type(x), type(x).__name__)


def _array(x, depth, where, count, last=None):
    """A rectangular nested array of numbers of exactly ``depth`` levels, as
    float64; ``last`` fixes the innermost length."""
    if depth == 0:
        return _number(x, where)
    if not isinstance(x, list):
        raise FileFormatError(f"{where} must be an array, got {_kind(x)}")
    if len(x) == 0:
        raise FileFormatError(f"{where} must not be empty")
    if depth == 1:
        count.add(len(x), where)
        vals = [_number(v, f"{where}[{i}]") for i, v in enumerate(x)]
        return np.array(vals, dtype=np.float64)
    subs = [_array(v, depth - 1, f"{where}[{i}]", count) for i, v in enumerate(x)]
    shape = subs[0].shape
    for i, a in enumerate(subs):
        if a.shape != shape:
            raise FileFormatError(f"{where}[{i}] has shape {a.shape}, but {where}[0] has shape {shape}: the array is not rectangular")
    return np.stack(subs)


def _field(d, key, where, types, required=True):
    if key not in d:
        if required:
            raise FileFormatError(f"{where} is missing the field {key!r}")
        return None
    v = d[key]
    if types is not None and not isinstance(v, types) or (isinstance(v, bool) and types in (int, (int,))):
        raise FileFormatError(f"{where}.{key} must be {_typename(types)}, got {_kind(v)}")
    return v


def _typename(t):
    names = {dict: "an object", list: "an array", str: "a string", bool: "a boolean", int: "an integer"}
    if isinstance(t, tuple):
        return " or ".join(names.get(x, x.__name__) for x in t)
    return names.get(t, t.__name__)


def _item(d, where, count):
    if not isinstance(d, dict):
        raise FileFormatError(f"{where} must be an object, got {_kind(d)}")
    kind = _field(d, "kind", where, str)
    if kind not in KINDS:
        raise FileFormatError(f"{where}.kind must be 'curve', 'surface' or 'solid', got {kind!r}")
    nd = {"curve": 1, "surface": 2, "solid": 3}[kind]
    deg = _field(d, "degree", where, list)
    kn = _field(d, "knots", where, list)
    cl = _field(d, "closed", where, list, required=False)
    for key, v in (("degree", deg), ("knots", kn)) + ((("closed", cl),) if cl is not None else ()):
        if len(v) != nd:
            raise FileFormatError(f"{where}.{key} must have {nd} entries for a {kind}, got {len(v)}")
    for i, p in enumerate(deg):
        if isinstance(p, bool) or not isinstance(p, int):
            raise FileFormatError(f"{where}.degree[{i}] must be an integer, got {_kind(p)}")
        if not 0 <= p <= 64:
            raise FileFormatError(f"{where}.degree[{i}] must be in [0, 64], got {p}")
    if cl is None:
        cl = [False] * nd
    for i, c in enumerate(cl):
        if not isinstance(c, bool):
            raise FileFormatError(f"{where}.closed[{i}] must be true or false, got {_kind(c)}")
    knots = [_array(k, 1, f"{where}.knots[{i}]", count) for i, k in enumerate(kn)]
    cp = _array(_field(d, "control_points", where, list), nd + 1, f"{where}.control_points", count)
    w = d.get("weights")
    weights = None if w is None else _array(w, nd, f"{where}.weights", count)
    if weights is not None and weights.shape != cp.shape[:-1]:
        raise FileFormatError(f"{where}.weights has shape {weights.shape}, but control_points has the net shape {cp.shape[:-1]}")
    for i, k in enumerate(knots):
        n = cp.shape[i]
        want = n + 2 * deg[i] + 1 if cl[i] else n + deg[i] + 1
        if len(k) != want:
            raise FileFormatError(f"{where}.knots[{i}] has {len(k)} knots, but {n} control points of degree {deg[i]} need {want}")
    name = d.get("name")
    if name is not None and not isinstance(name, str):
        raise FileFormatError(f"{where}.name must be a string or null, got {_kind(name)}")
    meta = d.get("metadata") or {}
    if not isinstance(meta, dict):
        raise FileFormatError(f"{where}.metadata must be an object, got {_kind(meta)}")
    try:
        s = KINDS[kind](cp, degree=deg, knots=[k.tolist() for k in knots] if nd > 1 else knots[0].tolist(), weights=weights, closed=cl if nd > 1 else cl[0])
    except (ValueError, TypeError) as exc:
        raise FileFormatError(f"{where}: {exc}") from None
    return Entry(name, s, meta)


def from_dict(doc) -> list:
    """The entries of a bsolid JSON document (as :func:`to_dict` makes it)."""
    if not isinstance(doc, dict):
        raise FileFormatError(f"the document must be a JSON object, got {_kind(doc)}")
    fmt = doc.get("format")
    if fmt != "bsolid":
        raise FileFormatError(f"format must be 'bsolid', got {fmt!r}" if "format" in doc else "the document is missing the field 'format' (is it a bsolid file?)")
    if "version" not in doc:
        raise FileFormatError("the document is missing the field 'version'")
    v = doc["version"]
    if isinstance(v, bool) or not isinstance(v, int):
        raise FileFormatError(f"version must be an integer, got {_kind(v)}")
    if v != FORMAT_VERSION:
        raise FileFormatError(f"unknown version {v}: this bsolid reads version {FORMAT_VERSION}")
    items = _field(doc, "items", "the document", list)
    if not items:
        raise FileFormatError("items must hold at least one spline")
    count = _Counter()
    return [_item(d, f"items[{i}]", count) for i, d in enumerate(items)]


def load_model(path) -> list:
    """All entries of a bsolid JSON file: a list of :class:`Entry` (name, spline, metadata)."""
    try:
        return from_dict(_parse_json(_read_bytes(path), str(path)))
    except FileFormatError as exc:
        msg = str(exc)
        raise FileFormatError(msg if msg.startswith(str(path)) else f"{path}: {msg}") from None
    except (MemoryError, RecursionError) as exc:
        raise FileFormatError(f"{path}: too large or too deeply nested ({type(exc).__name__})") from None


def load(path):
    """The spline of a one-spline bsolid JSON file (a list of splines for a model)."""
    entries = load_model(path)
    return entries[0].spline if len(entries) == 1 else [e.spline for e in entries]


# ----- peers -------------------------------------------------------------------


@contextlib.contextmanager
def _peer_file(path, what):
    """Turns the KeyError/TypeError/ValueError/IndexError of reading a malformed
    peer file into one FileFormatError naming the file and what it should be."""
    try:
        yield
    except FileFormatError:
        raise
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise FileFormatError(f"{path}: not a {what}: {type(exc).__name__} {exc}") from None


def read_geomdl(path) -> list:
    """Splines from a geomdl JSON file (``geomdl.exchange.export_json``): curves,
    surfaces and volumes, polynomial or rational. geomdl orders a volume's
    control points with w slowest, then u, then v."""
    doc = _parse_json(_read_bytes(path), str(path))
    with _peer_file(path, "geomdl JSON file of splines"):
        shape = doc["shape"]
        kind = shape["type"]
        out = []
        for i, d in enumerate(shape["data"]):
            pts = np.array(d["control_points"]["points"], dtype=float)
            w = d["control_points"].get("weights")
            w = None if w is None else np.array(w, dtype=float)
            if kind == "curve":
                out.append(BSplineCurve(pts, degree=d["degree"], knots=d["knotvector"], weights=w))
            elif kind == "surface":
                su, sv = d["size_u"], d["size_v"]
                out.append(BSplineSurface(pts.reshape(su, sv, -1), degree=(d["degree_u"], d["degree_v"]),
                                          knots=[d["knotvector_u"], d["knotvector_v"]], weights=None if w is None else w.reshape(su, sv)))
            elif kind == "volume":
                su, sv, sw = d["size_u"], d["size_v"], d["size_w"]
                P = pts.reshape(sw, su, sv, -1).transpose(1, 2, 0, 3)
                W = None if w is None else w.reshape(sw, su, sv).transpose(1, 2, 0)
                out.append(BSplineSolid(P, degree=(d["degree_u"], d["degree_v"], d["degree_w"]),
                                        knots=[d["knotvector_u"], d["knotvector_v"], d["knotvector_w"]], weights=W))
            else:
                raise FileFormatError(f"{path}: shape.type must be curve, surface or volume, got {kind!r}")
        return out


def write_geomdl(path, splines) -> None:
    """Write splines (all of one kind) as a geomdl JSON file, atomically."""
    items = [e.spline for e in _entries(splines)]
    kinds = {s._NDIR for s in items}
    if len(kinds) != 1:
        raise ValueError("a geomdl JSON file holds splines of one kind only (curves, surfaces or volumes)")
    nd = kinds.pop()
    if any(np.any(s.closed) for s in items):
        raise ValueError("geomdl has no closed (periodic) splines: write s.clamped() instead")
    data = []
    for s in items:
        d = {"type": "spline", "rational": s.rational, "dimension": s.dim}
        cp = np.asarray(s.control_points)
        if nd == 1:
            d.update(degree=s.degree, knotvector=s.knots.tolist())
            pts, w = cp, s.weights
        elif nd == 2:
            d.update(degree_u=s.degree[0], degree_v=s.degree[1], knotvector_u=s.knots[0].tolist(), knotvector_v=s.knots[1].tolist(),
                     size_u=s.shape[0], size_v=s.shape[1])
            pts, w = cp.reshape(-1, s.dim), None if s.weights is None else s.weights.ravel()
        else:
            d.update(degree_u=s.degree[0], degree_v=s.degree[1], degree_w=s.degree[2], knotvector_u=s.knots[0].tolist(),
                     knotvector_v=s.knots[1].tolist(), knotvector_w=s.knots[2].tolist(), size_u=s.shape[0], size_v=s.shape[1], size_w=s.shape[2])
            pts = cp.transpose(2, 0, 1, 3).reshape(-1, s.dim)
            w = None if s.weights is None else s.weights.transpose(2, 0, 1).ravel()
        d["control_points"] = {"points": pts.reshape(-1, s.dim).tolist()}
        if w is not None:
            d["control_points"]["weights"] = np.asarray(w).ravel().tolist()
        data.append(d)
    doc = {"shape": {"type": {1: "curve", 2: "surface", 3: "volume"}[nd], "count": len(data), "data": data}}
    atomic_write(path, json.dumps(doc, allow_nan=False, indent=1).encode())


def read_splinepy(path) -> list:
    """Splines from a splinepy JSON file (``splinepy.io.json.export``, without
    base64): BSpline and NURBS entries; splinepy orders control points with u fastest."""
    doc = _parse_json(_read_bytes(path), str(path))
    with _peer_file(path, "splinepy JSON file of BSpline/NURBS"):
        if doc.get("Base64Encoding"):
            raise FileFormatError(f"{path}: base64-encoded splinepy files are not supported; export with base64encoding=False")
        out = []
        for i, d in enumerate(doc["SplineList"]):
            typ = d["SplineType"]
            if typ not in ("BSpline", "NURBS"):
                raise FileFormatError(f"{path}: SplineList[{i}].SplineType {typ!r} is not supported (BSpline or NURBS)")
            deg = list(d["degrees"])
            kn = [list(k) for k in d["knot_vectors"]]
            pts = np.array(d["control_points"], dtype=float)
            nd = len(deg)
            sizes = [len(k) - p - 1 for k, p in zip(kn, deg)]
            P = pts.reshape(*sizes[::-1], -1).transpose(*range(nd - 1, -1, -1), nd)
            W = None
            if typ == "NURBS":
                W = np.array(d["weights"], dtype=float).reshape(*sizes[::-1]).transpose(*range(nd - 1, -1, -1))
            cls = {1: BSplineCurve, 2: BSplineSurface, 3: BSplineSolid}[nd]
            out.append(cls(P, degree=deg if nd > 1 else deg[0], knots=kn if nd > 1 else kn[0], weights=W))
        return out


def write_splinepy(path, splines) -> None:
    """Write splines as a splinepy JSON file (no base64), atomically."""
    items = [e.spline for e in _entries(splines)]
    lst = []
    for s in items:
        if np.any(s.closed):
            raise ValueError("splinepy JSON has no closed (periodic) splines: write s.clamped() instead")
        nd = s._NDIR
        cp = np.asarray(s.control_points)
        flat = cp.transpose(*range(nd - 1, -1, -1), nd).reshape(-1, s.dim)
        d = {"degrees": [int(x) for x in ([s.degree] if nd == 1 else s.degree)], "control_points": flat.tolist(),
             "knot_vectors": [np.asarray(k).tolist() for k in ([s.knots] if nd == 1 else s.knots)],
             "SplineType": "NURBS" if s.rational else "BSpline", "dim": s.dim, "para_dim": nd}
        if s.rational:
            d["weights"] = np.asarray(s.weights).transpose(*range(nd - 1, -1, -1)).reshape(-1, 1).tolist()
        lst.append(d)
    doc = {"Name": "SplineGroup", "NumberOfSplines": len(lst), "Base64Encoding": False, "SplineList": lst}
    atomic_write(path, json.dumps(doc, allow_nan=False, indent=1).encode())


def read_any(path) -> list:
    """Splines from any JSON file bsolid reads (bsolid, geomdl, splinepy), by content,
    or from Wolfram text (``.wl``, ``.m``: a nested list of control points)."""
    ext = os.path.splitext(str(path))[1].lower()
    if ext in (".wl", ".m", ".txt"):
        from . import wl

        try:
            text = _read_bytes(path).decode("utf-8")
        except UnicodeDecodeError:
            raise FileFormatError(f"{path}: not UTF-8 text") from None
        pts = np.asarray(wl.loads(text), dtype=float)
        nd = pts.ndim - 1
        if nd not in (1, 2, 3):
            raise FileFormatError(f"{path}: a nested list of points of 2 to 4 levels is needed, got {pts.ndim}")
        return [{1: BSplineCurve, 2: BSplineSurface, 3: BSplineSolid}[nd](pts)]
    doc = _parse_json(_read_bytes(path), str(path))
    if isinstance(doc, dict) and doc.get("format") == "bsolid":
        return [e.spline for e in load_model(path)]
    if isinstance(doc, dict) and "shape" in doc:
        return read_geomdl(path)
    if isinstance(doc, dict) and "SplineList" in doc:
        return read_splinepy(path)
    raise FileFormatError(f"{path}: neither a bsolid, a geomdl nor a splinepy JSON file")


# ----- meshes out ----------------------------------------------------------------


def export_mesh(obj, path, plot_points=None, color=(1.0, 0.82, 0.36)) -> None:
    """Write a spline's mesh (or a HexMesh / QuadMesh), by the extension:
    ``.vtu`` / ``.vtk`` hexahedra with point data (parameters, det J);
    ``.stl``, ``.obj``, ``.ply``, ``.off`` the boundary triangles (meshio);
    ``.glb`` / ``.gltf`` the boundary with vertex colours (trimesh). Atomic."""
    from .mesh import HexMesh, QuadMesh

    ext = os.path.splitext(str(path))[1].lower()
    if isinstance(obj, (BSplineSolid, BSplineSurface)):
        mesh = obj.mesh(plot_points)
    elif isinstance(obj, (HexMesh, QuadMesh)):
        mesh = obj
    else:
        raise TypeError(f"export_mesh needs a solid, a surface or a mesh, got {type(obj).__name__}")
    if ext in (".vtu", ".vtk"):
        m = mesh.to_meshio()
    elif ext in (".stl", ".obj", ".ply", ".off", ".glb", ".gltf"):
        if isinstance(mesh, HexMesh):
            tri = mesh.boundary(triangles=True)
        else:
            tri = mesh.triangles()
        pts = mesh.points if mesh.points.shape[1] == 3 else np.column_stack([mesh.points, np.zeros(len(mesh.points))])
        used = np.unique(tri)
        remap = np.full(len(pts), -1)
        remap[used] = np.arange(len(used))
        pts, tri = pts[used], remap[tri]
        if ext in (".glb", ".gltf"):
            import trimesh

            from matplotlib.colors import to_rgba

            rgba = (np.array(to_rgba(color)) * 255).astype(np.uint8)
            tm = trimesh.Trimesh(vertices=pts, faces=tri, vertex_colors=np.tile(rgba, (len(pts), 1)), process=False)
            data = tm.export(file_type=ext[1:])
            atomic_write(path, data if isinstance(data, bytes) else data.encode())
            return
        import meshio

        m = meshio.Mesh(pts, [("triangle", tri.astype(np.int32))])
    else:
        raise ValueError(f"path must end in .vtu, .vtk, .stl, .obj, .ply, .off, .glb or .gltf, got {str(path)!r}")
    _meshio_atomic(m, path, ext)


def _meshio_atomic(m, path, ext):
    import tempfile

    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".bsolid-", suffix=ext)
    os.close(fd)
    try:
        kw = {"binary": True} if ext in (".stl", ".ply") else {}
        m.write(tmp, **kw)
        with open(tmp, "rb") as fh:
            data = fh.read()
        os.unlink(tmp)
        atomic_write(path, data)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
