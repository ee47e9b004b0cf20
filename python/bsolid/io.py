"""Files: bsolid's own JSON format, the peers' formats (geomdl JSON,
splinepy JSON), and meshes out through meshio (VTU, VTK, STL, OBJ, PLY, OFF)
and trimesh (glTF / GLB).

Every write is atomic (a temporary file beside the target, fsync, rename),
so a failed save leaves the old file intact; a symlink stays a symlink and a
file keeps its permission bits. Every float64 comes back bit for bit; knots
are stored as given; the file-level metadata comes back as
``load_model(path).metadata``. Only regular files are read, at most
:data:`MAX_FILE_BYTES` of them. A bad file raises :class:`FileFormatError`
(a ``ValueError``) whose message names the file, the place in it and the
rule; a reader raises nothing else.

>>> import bsolid, tempfile, os
>>> from bsolid import shapes
>>> path = os.path.join(tempfile.mkdtemp(), "torus.json")
>>> bsolid.save(path, shapes.torus(), name="torus")
>>> bsolid.load(path) == shapes.torus()
True
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import json
import math
import os
import stat
import types
import warnings
from collections.abc import Mapping, Sequence

import numpy as np

from ._extras import require
from ._files import atomic_target, atomic_write, file_kind
from .splines import BSplineCurve, BSplineSolid, BSplineSurface

__all__ = [
    "FORMAT_VERSION", "FileFormatError", "PrecisionWarning", "ExportWarning", "Entry", "Model", "to_dict", "from_dict", "save", "load",
    "load_model", "read_geomdl", "write_geomdl", "read_splinepy", "write_splinepy", "export_mesh", "read_any",
]

FORMAT_VERSION = 1
#: Files larger than this (bytes) are refused: by their size before they are
#: read, and while reading (at most this many bytes plus one are read), so a
#: file that grows or reports no size never reads without end.
MAX_FILE_BYTES = 1 << 30
#: At most this many numbers in one file.
MAX_NUMBERS = 50_000_000
KINDS = {"curve": BSplineCurve, "surface": BSplineSurface, "solid": BSplineSolid}
NDIR_KIND = {1: "curve", 2: "surface", 3: "solid"}


class FileFormatError(ValueError):
    """A file that cannot be read: the message names the place and the rule."""


class PrecisionWarning(UserWarning):
    """An export lost geometry to its format's precision (float32 coordinates
    that make triangles degenerate)."""


class ExportWarning(UserWarning):
    """An export holds less than was asked for: the boundary of a solid that
    is not a closed surface."""


def _frozen_metadata(metadata, where):
    if metadata is None:
        return types.MappingProxyType({})
    if not isinstance(metadata, Mapping):
        raise TypeError(f"{where} must be a dict, got {type(metadata).__name__}")
    return types.MappingProxyType(copy.deepcopy(dict(metadata)))


@dataclasses.dataclass(frozen=True, slots=True)
class Entry:
    """One spline of a model file: ``name`` (a string or None), ``spline``,
    ``metadata`` (a read-only mapping, copied from the one given).

    Immutable like the spline: ``dataclasses.replace(entry, name="b")`` makes
    a changed copy."""

    name: str | None
    spline: BSplineCurve | BSplineSurface | BSplineSolid
    metadata: Mapping = dataclasses.field(default=None)

    def __post_init__(self):
        if self.name is not None and not isinstance(self.name, str):
            raise TypeError(f"Entry.name must be a string or None, got {type(self.name).__name__}")
        if not isinstance(self.spline, (BSplineCurve, BSplineSurface, BSplineSolid)):
            raise TypeError(f"Entry.spline must be a BSplineCurve, BSplineSurface or BSplineSolid, got {type(self.spline).__name__}")
        object.__setattr__(self, "metadata", _frozen_metadata(self.metadata, "Entry.metadata"))

    def __repr__(self):
        return f"Entry(name={self.name!r}, spline={self.spline!r})"


@dataclasses.dataclass(frozen=True, slots=True, init=False)
class Model(Sequence):
    """The entries of a model file: an immutable sequence of :class:`Entry`
    (``model[0]``, ``len(model)``, iteration), with the file's own
    ``metadata`` (a read-only mapping). :func:`load_model` returns one, and
    :func:`save` of a Model writes its metadata back, so that loading and
    saving keeps names and metadata."""

    entries: tuple
    metadata: Mapping

    def __init__(self, entries=(), metadata=None):
        items = tuple(entries)
        for i, e in enumerate(items):
            if not isinstance(e, Entry):
                raise TypeError(f"entries[{i}] must be an Entry, got {type(e).__name__}")
        object.__setattr__(self, "entries", items)
        object.__setattr__(self, "metadata", _frozen_metadata(metadata, "metadata"))

    def __getitem__(self, i):
        return self.entries[i]

    def __len__(self):
        return len(self.entries)

    @property
    def splines(self) -> list:
        """The splines of the entries, in order."""
        return [e.spline for e in self.entries]

    def __repr__(self):
        return f"Model({list(self.entries)!r}, metadata={dict(self.metadata)!r})"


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
    state = s._net_state() if s.rational else None
    if state is not None:
        # the result of an operation evaluates from its homogeneous net; the
        # control points above are derived from it, and w * P would rebuild a
        # net that differs in the last bit: the net itself makes the reader's
        # spline evaluate bit for bit the same
        d["homogeneous"] = {"net": np.asarray(state["net"]).tolist(), "weight_scale": float(state["weight_scale"])}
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
    dict or a list of :class:`Entry` (a model; a :class:`Model` brings its
    ``metadata`` unless ``metadata`` is given).

    Raises
    ------
    ValueError
        No spline at all (a file without items could not be read back).
    """
    if metadata is None and isinstance(obj, Model):
        metadata = obj.metadata
    entries = _entries(obj)
    if not entries:
        raise ValueError("a model must hold at least one spline, got none (a file without items cannot be read back)")
    if name is not None and len(entries) == 1:
        entries = [dataclasses.replace(entries[0], name=name)]
    if metadata is not None and not isinstance(metadata, Mapping):
        raise TypeError(f"metadata must be a dict, got {type(metadata).__name__}")
    return {
        "format": "bsolid",
        "version": FORMAT_VERSION,
        "metadata": dict(metadata or {}),
        "items": [_spline_dict(e.spline, e.name, e.metadata) for e in entries],
    }


def _path_first(func, path, obj):
    """A clear TypeError for the 0.1 argument order ``func(obj, path)``."""
    if isinstance(obj, (str, os.PathLike)) and not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"{func}() takes the path first: {func}(path, obj), got a {type(path).__name__} as the path")


def _dumps(doc) -> bytes:
    try:
        return json.dumps(doc, allow_nan=False, indent=1).encode()
    except ValueError as exc:  # NaN or infinity in metadata
        raise ValueError(f"metadata must hold finite numbers only (NaN and infinity are never written): {exc}") from None
    except TypeError as exc:
        raise TypeError(f"metadata must be JSON data (dicts, lists, strings, numbers, booleans, None): {exc}") from None


def save(path, obj, name=None, metadata=None) -> None:
    """Write ``obj`` (a spline, a list, a ``{name: spline}`` dict, entries or a
    :class:`Model`) as bsolid JSON, atomically. ``name`` names a single spline;
    ``metadata`` is the file's (default: a Model's own; per-spline metadata
    travels in an :class:`Entry`). Floats are written with 17 significant
    digits (Python's repr), so they read back bit for bit. Through a symlink
    the link's target is written; an existing file keeps its permission bits.

    Raises
    ------
    ValueError
        An empty model, metadata that is not finite JSON data, or a target that
        is not a regular file; nothing is written then.
    """
    _path_first("save", path, obj)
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


_O_READ = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)
_CHUNK = 1 << 20


def _regular(mode, path):
    if not stat.S_ISREG(mode):
        raise FileFormatError(f"{path}: is {file_kind(mode)}, not a regular file; bsolid reads only regular files")


def _read_bytes(path):
    """The bytes of the regular file ``path``, at most MAX_FILE_BYTES of them.

    FIFOs, devices, sockets and directories are refused by their kind before
    they are opened (so a FIFO never blocks), and again after opening (the
    file may have been swapped in between; O_NONBLOCK keeps that open from
    blocking); the size limit holds while reading, for files whose size is
    unknown or growing.
    """
    limit = MAX_FILE_BYTES
    try:
        st = os.stat(path)
        _regular(st.st_mode, path)
        if st.st_size > limit:
            raise FileFormatError(f"{path}: the file has {st.st_size} bytes, more than the limit of {limit} (io.MAX_FILE_BYTES)")
        fd = os.open(path, _O_READ)
        try:
            _regular(os.fstat(fd).st_mode, path)
            chunks, n = [], 0
            while True:
                b = os.read(fd, min(_CHUNK, limit + 1 - n))  # never more than limit + 1 bytes in all
                if not b:
                    return b"".join(chunks)
                chunks.append(b)
                n += len(b)
                if n > limit:
                    raise FileFormatError(f"{path}: the file has more than {limit} bytes, the limit (io.MAX_FILE_BYTES)")
        finally:
            os.close(fd)
    except FileFormatError:
        raise
    except OSError as exc:
        raise FileFormatError(f"{path}: cannot be read: {exc.strerror or exc}") from None
    except ValueError as exc:  # e.g. a NUL byte in the path
        raise FileFormatError(f"{path!r}: cannot be read: {exc}") from None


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


def _integer(v, where, lo=None, hi=None):
    """An integer field (booleans and floats refused), optionally in [lo, hi]."""
    if isinstance(v, bool) or not isinstance(v, int):
        raise FileFormatError(f"{where} must be an integer, got {_kind(v)}")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        rng = f"in [{lo}, {hi}]" if lo is not None and hi is not None else f"at least {lo}" if lo is not None else f"at most {hi}"
        raise FileFormatError(f"{where} must be {rng}, got {v}")
    return v


def _boolean(v, where):
    if not isinstance(v, bool):
        raise FileFormatError(f"{where} must be true or false, got {_kind(v)}")
    return v


def _plural(n, word):
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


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
    if d.get("homogeneous") is not None:
        s = _from_net(s, d["homogeneous"], f"{where}.homogeneous", count)
    return Entry(name, s, meta)


def _from_net(s, h, where, count):
    """The spline that evaluates from the stored homogeneous net, when that net
    derives exactly the stored control points and weights; else ``s`` (built
    from the points: the points are the file's public data, and an edited
    point wins over a stale net)."""
    from .splines import _rebuild_from_net

    if not isinstance(h, dict):
        raise FileFormatError(f"{where} must be an object, got {_kind(h)}")
    net = _array(_field(h, "net", where, list), 1, f"{where}.net", count)
    scale = _number(_field(h, "weight_scale", where, None), f"{where}.weight_scale")
    if not s.rational:
        raise FileFormatError(f"{where} is given for a spline without weights")
    core = s._s
    state = {"dim": core.dim, "degree": list(core.degree), "knots": [list(k) for k in core.knots], "n": list(s.shape),
             "closed": list(core.closed), "rational": True, "net": net, "weight_scale": scale}
    try:
        t = _rebuild_from_net(type(s), state)
    except (ValueError, TypeError) as exc:
        raise FileFormatError(f"{where}: {exc}") from None
    same = (np.asarray(t.control_points).tobytes() == np.asarray(s.control_points).tobytes()
            and np.asarray(t.weights).tobytes() == np.asarray(s.weights).tobytes())
    return t if same else s


def from_dict(doc) -> Model:
    """The entries of a bsolid JSON document (as :func:`to_dict` makes it), as a
    :class:`Model` (a list of :class:`Entry` with the file's ``metadata``)."""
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
    meta = doc.get("metadata")
    if meta is None:
        meta = {}
    if not isinstance(meta, dict):
        raise FileFormatError(f"metadata must be an object, got {_kind(meta)}")
    count = _Counter()
    return Model([_item(d, f"items[{i}]", count) for i, d in enumerate(items)], meta)


@contextlib.contextmanager
def _in_file(path, what=None):
    """Every failure of reading ``path`` as one FileFormatError whose message
    starts with the file's name; ``what`` names the format for errors that
    slipped past the checks (a KeyError, TypeError, ... of malformed data)."""
    try:
        yield
    except FileFormatError as exc:
        msg = str(exc)
        raise FileFormatError(msg if msg.startswith(f"{path}: ") else f"{path}: {msg}") from None
    except (MemoryError, RecursionError) as exc:
        raise FileFormatError(f"{path}: too large or too deeply nested ({type(exc).__name__})") from None
    except (KeyError, TypeError, ValueError, IndexError, OverflowError) as exc:
        raise FileFormatError(f"{path}: not a {what or 'readable file'}: {type(exc).__name__} {exc}") from None


def _read_json(path):
    return _parse_json(_read_bytes(path), str(path))


def load_model(path) -> Model:
    """All entries of a bsolid JSON file: a :class:`Model`, the list of
    :class:`Entry` (name, spline, metadata), with the file's ``metadata``.

    Raises
    ------
    FileFormatError
        Anything wrong with the file (its kind, its size, its content); the
        message starts with the path.
    """
    with _in_file(path, "bsolid JSON file"):
        return from_dict(_read_json(path))


def load(path):
    """The spline of a bsolid JSON file that holds one (:func:`load_model`
    reads a file of several, with their names and metadata).

    Raises
    ------
    FileFormatError
        Anything wrong with the file, or a file of several splines; the
        message starts with the path.
    """
    model = load_model(path)
    if len(model) != 1:
        raise FileFormatError(f"{path}: holds {len(model)} splines, load() reads a file of one; load_model(path) reads them all")
    return model[0].spline


# ----- peers -------------------------------------------------------------------


def _spline(cls, where, cp, degree, knots, weights):
    """A spline from checked arrays; the core's own rules become FileFormatErrors at ``where``."""
    nd = cls._NDIR
    try:
        return cls(cp, degree=degree if nd > 1 else degree[0], knots=[k.tolist() for k in knots] if nd > 1 else knots[0].tolist(), weights=weights)
    except (ValueError, TypeError) as exc:
        raise FileFormatError(f"{where}: {exc}") from None


def read_geomdl(path) -> list:
    """Splines from a geomdl JSON file (``geomdl.exchange.export_json``): curves,
    surfaces and volumes, polynomial or rational. geomdl orders a volume's
    control points with w slowest, then u, then v.

    Every count (``shape.count``, ``size_u`` ..., ``dimension``) is checked
    against the data, and every number must be a JSON number.

    Raises
    ------
    FileFormatError
        The message names the file and the field.
    """
    with _in_file(path, "geomdl JSON file of splines"):
        return _geomdl_splines(_read_json(path))


def _geomdl_splines(doc):
    if not isinstance(doc, dict):
        raise FileFormatError(f"the document must be a JSON object, got {_kind(doc)}")
    shape = _field(doc, "shape", "the document", dict)
    kind = _field(shape, "type", "shape", str)
    nd = {"curve": 1, "surface": 2, "volume": 3}.get(kind)
    if nd is None:
        raise FileFormatError(f"shape.type must be 'curve', 'surface' or 'volume', got {kind!r}")
    data = _field(shape, "data", "shape", list)
    if not data:
        raise FileFormatError("shape.data must hold at least one spline")
    if "count" in shape:
        c = _integer(shape["count"], "shape.count")
        if c != len(data):
            raise FileFormatError(f"shape.count is {c}, but shape.data holds {_plural(len(data), 'spline')}")
    count = _Counter()
    return [_geomdl_one(d, f"shape.data[{i}]", nd, count) for i, d in enumerate(data)]


def _geomdl_one(d, where, nd, count):
    if not isinstance(d, dict):
        raise FileFormatError(f"{where} must be an object, got {_kind(d)}")
    if "type" in d and d["type"] != "spline":
        raise FileFormatError(f"{where}.type must be 'spline', got {d['type']!r}")
    suffix = [""] if nd == 1 else ["_u", "_v", "_w"][:nd]
    deg = [_integer(_field(d, f"degree{x}", where, None), f"{where}.degree{x}") for x in suffix]
    knots = [_array(_field(d, f"knotvector{x}", where, None), 1, f"{where}.knotvector{x}", count) for x in suffix]
    cpd = _field(d, "control_points", where, dict)
    pts = _array(_field(cpd, "points", f"{where}.control_points", None), 2, f"{where}.control_points.points", count)
    npts, dim = pts.shape
    if "dimension" in d:
        dm = _integer(d["dimension"], f"{where}.dimension", 1)
        if dm != dim:
            raise FileFormatError(f"{where}.dimension is {dm}, but the points have {dim} coordinates")
    if nd == 1:
        sizes = [npts]
    else:
        sizes = [_integer(_field(d, f"size{x}", where, None), f"{where}.size{x}", 1) for x in suffix]
        need = math.prod(sizes)
        if need != npts:
            grid = " x ".join(f"size{x} {n}" for x, n in zip(suffix, sizes))
            raise FileFormatError(f"{where}.control_points.points has {npts} points, but {grid} need {need}")
    w = cpd.get("weights")
    weights = None
    if w is not None:
        weights = _array(w, 1, f"{where}.control_points.weights", count)
        if len(weights) != npts:
            raise FileFormatError(f"{where}.control_points.weights has {len(weights)} entries, but there are {npts} points")
    if "rational" in d and _boolean(d["rational"], f"{where}.rational") and weights is None:
        raise FileFormatError(f"{where}.rational is true, but control_points has no weights")
    if nd == 1:
        return _spline(BSplineCurve, where, pts, deg, knots, weights)
    if nd == 2:
        su, sv = sizes
        return _spline(BSplineSurface, where, pts.reshape(su, sv, dim), deg, knots, None if weights is None else weights.reshape(su, sv))
    su, sv, sw = sizes
    P = pts.reshape(sw, su, sv, dim).transpose(1, 2, 0, 3)
    W = None if weights is None else weights.reshape(sw, su, sv).transpose(1, 2, 0)
    return _spline(BSplineSolid, where, np.ascontiguousarray(P), deg, knots, None if W is None else np.ascontiguousarray(W))


def write_geomdl(path, splines) -> None:
    """Write splines (all of one kind) as a geomdl JSON file, atomically."""
    items = [e.spline for e in _entries(splines)]
    if not items:
        raise ValueError("a geomdl JSON file must hold at least one spline, got none")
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
    base64): BSpline and NURBS entries; splinepy orders control points with u fastest.

    Every count (``NumberOfSplines``, ``para_dim``, ``dim``, the number of
    control points the knot vectors and degrees give) is checked against the
    data, and every number must be a JSON number.

    Raises
    ------
    FileFormatError
        The message names the file and the field.
    """
    with _in_file(path, "splinepy JSON file of BSpline/NURBS"):
        return _splinepy_splines(_read_json(path))


def _splinepy_splines(doc):
    if not isinstance(doc, dict):
        raise FileFormatError(f"the document must be a JSON object, got {_kind(doc)}")
    if "Base64Encoding" in doc and _boolean(doc["Base64Encoding"], "Base64Encoding"):
        raise FileFormatError("base64-encoded splinepy files are not supported; export with base64encoding=False")
    lst = _field(doc, "SplineList", "the document", list)
    if not lst:
        raise FileFormatError("SplineList must hold at least one spline")
    if "NumberOfSplines" in doc:
        c = _integer(doc["NumberOfSplines"], "NumberOfSplines")
        if c != len(lst):
            raise FileFormatError(f"NumberOfSplines is {c}, but SplineList holds {_plural(len(lst), 'spline')}")
    count = _Counter()
    return [_splinepy_one(d, f"SplineList[{i}]", count) for i, d in enumerate(lst)]


def _splinepy_one(d, where, count):
    if not isinstance(d, dict):
        raise FileFormatError(f"{where} must be an object, got {_kind(d)}")
    typ = _field(d, "SplineType", where, str)
    if typ not in ("BSpline", "NURBS"):
        raise FileFormatError(f"{where}.SplineType {typ!r} is not supported (BSpline or NURBS)")
    degl = _field(d, "degrees", where, list)
    nd = len(degl)
    if not 1 <= nd <= 3:
        raise FileFormatError(f"{where}.degrees must have 1 to 3 entries, got {nd}")
    if "para_dim" in d:
        pd = _integer(d["para_dim"], f"{where}.para_dim")
        if pd != nd:
            raise FileFormatError(f"{where}.para_dim is {pd}, but degrees has {nd} entries")
    # the counts of control points follow from the knots (the core checks the degree)
    deg = [_integer(p, f"{where}.degrees[{k}]", 0) for k, p in enumerate(degl)]
    kvl = _field(d, "knot_vectors", where, list)
    if len(kvl) != nd:
        raise FileFormatError(f"{where}.knot_vectors has {len(kvl)} entries, but degrees has {nd}")
    knots = [_array(k, 1, f"{where}.knot_vectors[{i}]", count) for i, k in enumerate(kvl)]
    sizes = []
    for i, (k, p) in enumerate(zip(knots, deg)):
        if len(k) < p + 2:
            raise FileFormatError(f"{where}.knot_vectors[{i}] has {len(k)} knots, too few for degree {p} (at least {p + 2})")
        sizes.append(len(k) - p - 1)
    pts = _array(_field(d, "control_points", where, None), 2, f"{where}.control_points", count)
    npts, dim = pts.shape
    if "dim" in d:
        dm = _integer(d["dim"], f"{where}.dim", 1)
        if dm != dim:
            raise FileFormatError(f"{where}.dim is {dm}, but the control points have {dim} coordinates")
    need = math.prod(sizes)
    if npts != need:
        raise FileFormatError(f"{where}.control_points has {npts} points, but the knot vectors and degrees give {' x '.join(map(str, sizes))} = {need}")
    W = None
    if typ == "NURBS":
        w = _field(d, "weights", where, list)
        if w and isinstance(w[0], list):
            W = _array(w, 2, f"{where}.weights", count)
            if W.shape[1] != 1:
                raise FileFormatError(f"{where}.weights must hold one weight per row, got rows of {W.shape[1]}")
            W = W[:, 0]
        else:
            W = _array(w, 1, f"{where}.weights", count)
        if len(W) != npts:
            raise FileFormatError(f"{where}.weights has {len(W)} entries, but there are {npts} control points")
    elif d.get("weights") is not None:
        raise FileFormatError(f"{where}.weights is given for a BSpline (only a NURBS has weights)")
    # u runs fastest in the file: reverse the axes into bsolid's u-slowest order
    rev = tuple(range(nd - 1, -1, -1))
    P = np.ascontiguousarray(pts.reshape(*sizes[::-1], dim).transpose(*rev, nd))
    if W is not None:
        W = np.ascontiguousarray(W.reshape(*sizes[::-1]).transpose(*rev))
    cls = {1: BSplineCurve, 2: BSplineSurface, 3: BSplineSolid}[nd]
    return _spline(cls, where, P, deg, knots, W)


def write_splinepy(path, splines) -> None:
    """Write splines as a splinepy JSON file (no base64), atomically."""
    items = [e.spline for e in _entries(splines)]
    if not items:
        raise ValueError("a splinepy JSON file must hold at least one spline, got none")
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
    or from Wolfram text (``.wl``, ``.m``, ``.txt``: a nested list of control points).

    Raises
    ------
    FileFormatError
        Anything wrong with the file (a Wolfram syntax error too); the message
        starts with the path.
    """
    ext = os.path.splitext(str(path))[1].lower()
    if ext in (".wl", ".m", ".txt"):
        with _in_file(path, "Wolfram list of control points"):
            return [_wl_spline(_read_bytes(path))]
    with _in_file(path, "bsolid, geomdl or splinepy JSON file"):
        doc = _read_json(path)
        if isinstance(doc, dict) and doc.get("format") == "bsolid":
            return [e.spline for e in from_dict(doc)]
        if isinstance(doc, dict) and "shape" in doc:
            return _geomdl_splines(doc)
        if isinstance(doc, dict) and "SplineList" in doc:
            return _splinepy_splines(doc)
        raise FileFormatError("neither a bsolid, a geomdl nor a splinepy JSON file")


def _wl_spline(data):
    from . import wl

    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise FileFormatError(f"not UTF-8 text (byte {exc.start})") from None
    try:
        value = wl.loads(text)
    except wl.WLSyntaxError as exc:
        raise FileFormatError(str(exc)) from None
    try:
        pts = np.array(value, dtype=float)
    except ValueError:
        raise FileFormatError("the control points are not a rectangular nested list") from None
    nd = pts.ndim - 1
    if nd not in (1, 2, 3):
        raise FileFormatError(f"a nested list of points of 2 to 4 levels is needed, got {pts.ndim}")
    cls = {1: BSplineCurve, 2: BSplineSurface, 3: BSplineSolid}[nd]
    try:
        return cls(pts)
    except (ValueError, TypeError) as exc:
        raise FileFormatError(str(exc)) from None


# ----- meshes out ----------------------------------------------------------------


#: Formats that store coordinates as float32 (the others keep float64).
FLOAT32_FORMATS = (".stl", ".glb", ".gltf")
_MESHIO_FORMAT = {".vtu": "vtu", ".vtk": "vtk", ".stl": "stl", ".obj": "obj", ".ply": "ply", ".off": "off"}


def export_mesh(path, obj, plot_points=None, color=(1.0, 0.82, 0.36), *, cells="linear") -> None:
    """Write a spline's mesh (or a HexMesh, QuadMesh or TriangleMesh), by the extension:
    ``.vtu`` / ``.vtk`` hexahedra with point data (parameters, det J);
    with ``cells="bezier"`` a ``.vtu`` of the spline's exact rational Bézier
    cells instead (a curve too; :func:`bsolid.iga.write_vtk_bezier`, needs
    ``bsolid[vtk]``);
    ``.stl``, ``.obj``, ``.ply``, ``.off`` the boundary triangles (meshio);
    ``.glb`` / ``.gltf`` (one self-contained file) the boundary with vertex
    colours (trimesh). Atomic.

    Raises
    ------
    ValueError
        An unknown extension, or points of more than 3 coordinates (no format
        holds them).

    Warns
    -----
    PrecisionWarning
        A float32 format (STL, glTF/GLB) on which triangles become degenerate
        after the cast to float32, with their number.
    ExportWarning
        A solid's boundary that is not a closed surface (a solid's always is;
        an open one means the meshing lost faces).

    An export that would hold nothing (no cells, or no boundary triangles)
    is refused with a ValueError and writes no file.
    """
    _path_first("export_mesh", path, obj)
    from .mesh import HexMesh, QuadMesh, TriangleMesh

    if cells not in ("linear", "bezier"):
        raise ValueError(f"cells must be 'linear' or 'bezier', got {cells!r}")
    if cells == "bezier":
        from . import iga

        if os.path.splitext(str(path))[1].lower() != ".vtu":
            raise ValueError(f"cells='bezier' writes .vtu only (VTK's Bézier cells), got {str(path)!r}")
        iga.write_vtk_bezier(path, obj)
        return

    ext = os.path.splitext(str(path))[1].lower()
    if ext not in _MESHIO_FORMAT and ext not in (".glb", ".gltf"):
        raise ValueError(f"path must end in .vtu, .vtk, .stl, .obj, .ply, .off, .glb or .gltf, got {str(path)!r}")
    fmt = ext[1:].upper()
    if isinstance(obj, (BSplineSolid, BSplineSurface)):
        if obj.dim > 3:
            raise ValueError(f"{fmt} holds points of at most 3 coordinates, got {obj.dim} (a {type(obj).__name__} in R^{obj.dim})")
        mesh = obj.mesh(plot_points)
    elif isinstance(obj, (HexMesh, QuadMesh, TriangleMesh)):
        mesh = obj
    else:
        raise TypeError(f"export_mesh needs a solid, a surface or a mesh, got {type(obj).__name__}")
    dim = mesh.points.shape[1]
    if dim > 3:
        raise ValueError(f"{fmt} holds points of at most 3 coordinates, got {dim}")
    if len(mesh.cells) == 0:
        raise ValueError(f"nothing to write to {str(path)!r}: the mesh has no cells")
    if ext in (".vtu", ".vtk"):
        m = mesh.to_meshio()
        if dim < 3:
            m.points = _pad3(m.points)
        _meshio_atomic(m, path, ext)
        return
    if isinstance(mesh, HexMesh):
        tri = mesh.boundary(triangles=True)
    else:
        tri = mesh.triangles()
    tri = np.asarray(tri, dtype=np.int64).reshape(-1, 3)
    if len(tri) == 0:
        raise ValueError(f"nothing to write to {str(path)!r}: the mesh has no boundary triangles")
    if isinstance(mesh, HexMesh) and not mesh.boundary_mesh().is_closed():
        warnings.warn(
            f"the boundary written to {str(path)!r} is not a closed surface ({len(tri)} triangles), "
            "though a solid's boundary is: the meshing lost faces",
            ExportWarning, stacklevel=2,
        )
    pts = _pad3(np.asarray(mesh.points, dtype=np.float64))
    used = np.unique(tri)
    remap = np.full(len(pts), -1)
    remap[used] = np.arange(len(used))
    pts, tri = pts[used], remap[tri]
    if ext in FLOAT32_FORMATS:
        _warn_float32(pts, tri, fmt)
    if ext in (".glb", ".gltf"):
        trimesh = require("trimesh", "io", f"export_mesh to {ext}")

        from matplotlib.colors import to_rgba

        rgba = (np.array(to_rgba(color)) * 255).astype(np.uint8)
        tm = trimesh.Trimesh(vertices=pts, faces=tri, vertex_colors=np.tile(rgba, (len(pts), 1)), process=False)
        if ext == ".glb":
            data = tm.export(file_type="glb")
        else:
            # one file: the buffers embedded as data URIs (trimesh otherwise
            # returns a dict of the .gltf and its separate .bin files)
            files = tm.export(file_type="gltf", embed_buffers=True)
            data = files["model.gltf"] if isinstance(files, dict) else files
        atomic_write(path, data if isinstance(data, bytes) else data.encode())
        return
    meshio = require("meshio", "io", f"export_mesh to {ext}")
    _meshio_atomic(meshio.Mesh(pts, [("triangle", tri.astype(np.int32))]), path, ext)


def _pad3(points):
    points = np.asarray(points, dtype=np.float64)
    if points.shape[1] >= 3:
        return points
    return np.column_stack([points, np.zeros((len(points), 3 - points.shape[1]))])


def _degenerate(p, tri):
    """Which triangles have zero area (coordinates as given, cross product in float64)."""
    a, b, c = (p[tri[:, k]].astype(np.float64) for k in range(3))
    n = np.cross(b - a, c - a)
    return ~np.any(n != 0, axis=1)


def _warn_float32(pts, tri, fmt):
    if len(tri) == 0:
        return
    with np.errstate(over="ignore", invalid="ignore"):
        p32 = pts.astype(np.float32)
        lost = _degenerate(p32, tri) & ~_degenerate(pts, tri)
        lost |= ~np.all(np.isfinite(p32[tri]), axis=(1, 2))
    n = int(lost.sum())
    if n:
        warnings.warn(
            f"{fmt} stores float32 coordinates: {n} of {len(tri)} triangles become degenerate (zero area) after the cast; "
            "move the geometry near the origin (or scale it), or export to a float64 format (VTU, VTK, PLY, OBJ, OFF)",
            PrecisionWarning,
            stacklevel=3,
        )


def _meshio_atomic(m, path, ext):
    kw = {"binary": True} if ext in (".stl", ".ply") else {}
    with atomic_target(path) as tmp:
        m.write(tmp, file_format=_MESHIO_FORMAT[ext], **kw)
