"""A scene as the viewer draws it: one BSV1 blob (docs/viewer-format.md).

Solids and surfaces come from ``bsolid._shell`` (their faces sampled
directly, exact normals), so a view costs plot points squared; a hex mesh is
built only for ``cells=True``. Every array travels as float32 / uint32 /
uint8 in the body, the manifest carries names, styles and offsets.

>>> import bsolid
>>> from bsolid import plot, shapes
>>> from bsolid.viewer.geometry import encode, decode
>>> blob = encode(plot.Scene().add(shapes.torus(2.0, 1.0), field="det_J"), compress=False)
>>> blob[:4]
b'BSV1'
>>> manifest, arrays = decode(blob)
>>> [p["kind"] for p in manifest["items"][0]["parts"]]
['mesh', 'lines']
>>> manifest["fields"][0]["name"]
'det J'
"""

from __future__ import annotations

import gzip
import json
import struct

import numpy as np

from .. import _shell
from .._shell import field_name as _field_name
from .._shell import field_values as _field_values
from .._shell import mesh_field as _mesh_field
from ..mesh import HexMesh, QuadMesh, TriangleMesh
from ..splines import BSplineCurve, BSplineSolid, BSplineSurface

__all__ = ["encode", "decode", "MAX_TRIANGLES", "CUT_POINTS", "scene_of"]

MAGIC = b"BSV1"
VERSION = 1
#: The most triangles a view may hold: beyond this a browser runs out of
#: memory (a ValueError says so before any sampling).
MAX_TRIANGLES = 20_000_000
#: The most samples per direction of a solid's volume grid (its cut caps).
CUT_POINTS = 33
#: Pixels per typographic point (matplotlib's sizes are in points at 72 dpi,
#: the page's in CSS pixels at 96).
PX_PER_PT = 96 / 72

_DTYPES = {"float32": np.float32, "uint32": np.uint32, "uint8": np.uint8, "float64": np.float64}


def _rgb(color, default):
    from matplotlib.colors import to_rgb

    return [round(float(c), 6) for c in to_rgb(default if color is None else color)]


class _Body:
    """The body of a blob being built: arrays appended at 4-byte offsets."""

    def __init__(self):
        self.chunks, self.buffers, self.size = [], [], 0
        self.triangles = 0
        self.lo = np.full(3, np.inf)
        self.hi = np.full(3, -np.inf)

    def add(self, array, dtype):
        a = np.ascontiguousarray(array, dtype=dtype)
        if a.dtype.itemsize == 8 and self.size % 8:  # a float64 buffer starts at a multiple of 8
            self.chunks.append(b"\0" * 4)
            self.size += 4
        raw = a.tobytes()
        self.buffers.append({"offset": self.size, "length": len(raw), "dtype": np.dtype(dtype).name, "shape": list(a.shape)})
        pad = (-len(raw)) % 4
        self.chunks.append(raw + b"\0" * pad)
        self.size += len(raw) + pad
        return len(self.buffers) - 1

    def extent(self, pts):
        if len(pts):
            self.lo = np.minimum(self.lo, pts.min(axis=0))
            self.hi = np.maximum(self.hi, pts.max(axis=0))

    def count(self, n, what):
        self.triangles += int(n)
        if self.triangles > MAX_TRIANGLES:
            raise ValueError(f"the view would hold {self.triangles:,} triangles ({what}), more than a browser draws "
                             f"(MAX_TRIANGLES = {MAX_TRIANGLES:,}): lower plot_points")

    def mesh(self, points, triangles, color, opacity, normals=None, params=None, field=None, values=None):
        pts = _shell._lift(points)
        self.extent(pts)
        part = {"kind": "mesh", "positions": self.add(pts, np.float32), "indices": self.add(triangles, np.uint32),
                "color": color, "opacity": float(opacity)}
        if normals is not None:
            part["normals"] = self.add(normals, np.float32)
        if params is not None:
            part["params"] = self.add(params, np.float32)
        if field is not None:
            part["field"], part["values"] = field, self.add(values, np.float32)
        return part

    def lines(self, segments, color, width, params=None):
        seg = _shell._lift(np.asarray(segments, dtype=float).reshape(-1, np.shape(segments)[-1]))
        self.extent(seg)
        part = {"kind": "lines", "positions": self.add(seg, np.float32), "color": color, "width": round(float(width), 3)}
        if params is not None:
            part["params"] = self.add(np.asarray(params).reshape(len(seg), -1), np.float32)
        return part

    def points(self, pts, color, size):
        pts = _shell._lift(np.asarray(pts, dtype=float).reshape(-1, np.shape(pts)[-1]))
        self.extent(pts)
        return {"kind": "points", "positions": self.add(pts, np.float32), "color": color, "size": round(float(size), 3)}


def _segments(polyline):
    p = np.asarray(polyline, dtype=float)
    return np.stack([p[:-1], p[1:]], axis=1).reshape(-1, p.shape[-1]) if len(p) >= 2 else np.zeros((0, p.shape[-1]))


def _lw(st, default):
    return (st.linewidth or default) * PX_PER_PT


def _ps(size):
    # matplotlib's marker size is an area in points^2: its diameter in pixels
    return max(2.0, float(np.sqrt(size)) * PX_PER_PT)


class _Fields:
    """The scalar fields of a scene, one per item that asks for one."""

    def __init__(self, body):
        self.body, self.fields = body, []

    def add(self, name, values_list, colormap):
        import matplotlib

        lo, hi = _shell.field_range(values_list)
        lut = (np.asarray(matplotlib.colormaps[colormap](np.linspace(0, 1, 256)))[:, :3] * 255 + 0.5).astype(np.uint8)
        self.fields.append({"name": name, "range": [lo, hi], "lut": self.body.add(lut, np.uint8), "colormap": colormap})
        return len(self.fields) - 1


def _det_grid(solid, ts):
    J = np.stack([solid.evaluate_grid(*ts, deriv=tuple(int(k == a) for k in range(3))) for a in range(3)], axis=-1)
    return np.linalg.det(J)


def _volume(body, solid, ts, field, fields_vals):
    """The volume grid of a solid (its cut caps): at most CUT_POINTS samples
    per direction, the knots kept when they fit."""
    vs = []
    for d, t in enumerate(ts):
        if len(t) > CUT_POINTS:
            lo, hi = solid.domain[d]
            t = np.linspace(lo, hi, CUT_POINTS)
            t[-1] = hi
        vs.append(t)
    pts = solid.evaluate_grid(*vs).reshape(-1, 3)
    vol = {"shape": [len(t) for t in vs], "positions": body.add(pts, np.float32), "samples": [body.add(t, np.float32) for t in vs],
           "closed": [bool(c) for c in solid.closed]}
    vals = None
    if field is not None:
        det = _det_grid(solid, vs).ravel() if isinstance(field, str) else None
        params = np.stack(np.meshgrid(*vs, indexing="ij"), axis=-1).reshape(-1, 3)
        vals = _field_values(field, solid, params, pts, det)
        fields_vals.append(vals)
    return vol, vals


def _count_solid(body, solid, ts):
    n = 0
    for d in range(3):
        if not solid.closed[d]:
            a, b = (len(ts[k]) for k in range(3) if k != d)
            n += 4 * (a - 1) * (b - 1)
    body.count(n, f"the boundary of a solid sampled {' x '.join(str(len(t)) for t in ts)}")


def _item(body, fields, item, st, opt, index):
    """One scene item as a manifest item (its parts), its arrays in the body."""
    from ..plot import GOLD, MMA_BLUE, Lattice, Lines, Points

    name = opt.get("name") or f"{type(item).__name__} {index}"
    op = float(st.opacity)
    field = opt.get("field")
    cmap = opt.get("colormap") or "viridis"
    out = {"name": name, "opacity": op, "parts": []}
    parts = out["parts"]
    pp = opt.get("plot_points")
    # the core's default density (every knot, 2 to 8 samples per span): the
    # normals are exact, so smooth shading needs fewer samples than flat faces
    per_span = None
    if isinstance(item, BSplineSolid) and not opt.get("cells"):
        out["type"] = "solid"
        out["domain"] = [list(map(float, d)) for d in item.domain]
        ts = _shell.samples(item, pp, per_span)
        _count_solid(body, item, ts)
        sheets = _shell.solid_shell(item, pp, per_span)
        color = _rgb(st.color, GOLD)
        if sheets:
            offs = np.cumsum([0] + [sh.points.shape[0] * sh.points.shape[1] for sh in sheets])
            P = np.concatenate([sh.points.reshape(-1, 3) for sh in sheets])
            N = np.concatenate([sh.normals.reshape(-1, 3) for sh in sheets])
            U = np.concatenate([sh.params.reshape(-1, 3) for sh in sheets])
            T = np.concatenate([sh.triangles + o for sh, o in zip(sheets, offs)])
            fid = vals = None
            vol_vals = []
            if field is not None:
                det = np.concatenate([sh.det.ravel() for sh in sheets]) if item.dim == 3 else None
                vals = _field_values(field, item, U, P, det)
            if item.dim == 3:
                vol, vv = _volume(body, item, ts, field, vol_vals)
                vol["color"] = color
                out["volume"] = vol
            if field is not None:
                fid = fields.add(_field_name(field), [vals] + vol_vals, cmap)
                if item.dim == 3:
                    out["volume"]["field"], out["volume"]["values"] = fid, body.add(vol_vals[0], np.float32)
            parts.append(body.mesh(P, T, color, op, normals=N, params=U, field=fid, values=vals))
        if opt.get("knot_lines", True):
            lines = _shell.knot_lines(item, sheets)
            if lines:
                seg = np.concatenate([_segments(c) for c, _ in lines])
                par = np.concatenate([_segments(p) for _, p in lines])
                parts.append(body.lines(seg, _rgb(st.edgecolor, "0.25"), _lw(st, 0.6), params=par))
        if not sheets:
            corners = item.evaluate(np.array(np.meshgrid(*item.domain, indexing="ij")).reshape(3, -1).T)
            parts.append(body.points(corners, color, _ps(st.pointsize or 25)))
    elif isinstance(item, (BSplineSolid, HexMesh)):
        out["type"] = "hexmesh"
        m = item.mesh(pp) if isinstance(item, BSplineSolid) else item
        if opt.get("cells"):
            quads = m.faces().reshape(-1, 4)
        else:
            q, t = m.boundary_faces()
            quads = q
        tris = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
        if not opt.get("cells") and isinstance(item, HexMesh):
            tris = np.concatenate([tris, m.boundary_faces()[1]])
        body.count(len(tris), "hexahedral cells' faces")
        default = "white" if opt.get("cells") else GOLD
        fid = vals = None
        if field is not None:
            vals = _mesh_field(field, m)
            fid = fields.add(_field_name(field), [vals], cmap)
        parts.append(body.mesh(m.points, tris, _rgb(st.color, default), op, field=fid, values=vals))
        from ..mesh import _edges

        e = np.unique(np.sort(_edges(quads), axis=1), axis=0)
        parts.append(body.lines(m.points[e].reshape(-1, 3), _rgb(st.edgecolor, MMA_BLUE), _lw(st, 0.5)))
    elif isinstance(item, BSplineSurface):
        out["type"] = "surface"
        sh = _shell.surface_sheet(item, pp, per_span)
        body.count(len(sh.triangles), "the surface")
        color = _rgb(st.color, GOLD if item.dim == 3 else MMA_BLUE)
        fid = vals = None
        P = sh.points.reshape(-1, 3)
        U = sh.params.reshape(-1, 2)
        if field is not None:
            vals = _field_values(field, item, U, P, None)
            fid = fields.add(_field_name(field), [vals], cmap)
        parts.append(body.mesh(P, sh.triangles, color, op, normals=sh.normals.reshape(-1, 3), params=U, field=fid, values=vals))
        lines = _shell.knot_lines(item)
        if lines:
            parts.append(body.lines(np.concatenate([_segments(c) for c, _ in lines]), _rgb(st.edgecolor, "0.25"), _lw(st, 0.6),
                                    params=np.concatenate([_segments(p) for _, p in lines])))
        if opt.get("net") is None or opt.get("net"):
            lat = Lattice(item).styled(colors=("0.45",) * 3, point_color="red", linewidth=1.0, pointsize=18)
            parts += _lattice(body, lat)
    elif isinstance(item, (QuadMesh, TriangleMesh)):
        out["type"] = "trimesh" if item.cells.shape[1] == 3 else "quadmesh"
        tris = item.triangles()
        body.count(len(tris), "the mesh")
        fid = vals = None
        if field is not None:
            vals = _mesh_field(field, item)
            fid = fields.add(_field_name(field), [vals], cmap)
        parts.append(body.mesh(item.points, tris, _rgb(st.color, MMA_BLUE), op, field=fid, values=vals))
        if st.edgecolor is not None:
            from ..mesh import _edges

            e = np.unique(np.sort(_edges(item.cells), axis=1), axis=0)
            parts.append(body.lines(_shell._lift(item.points)[e].reshape(-1, 3), _rgb(st.edgecolor, "0.3"), _lw(st, 0.5)))
    elif isinstance(item, BSplineCurve):
        out["type"] = "curve"
        c = item.sample(pp, per_span=None if pp else 16)
        parts.append(body.lines(_segments(c), _rgb(st.color, MMA_BLUE), _lw(st, 2.0)))
        if opt.get("polygon") is None or opt.get("polygon"):
            parts.append(body.lines(_segments(item.control_points), _rgb("green", None), 1.0 * PX_PER_PT))
            parts.append(body.points(item.control_points, _rgb("red", None), _ps(st.pointsize or 25)))
    elif isinstance(item, Lattice):
        out["type"] = "lattice"
        parts += _lattice(body, item)
    elif isinstance(item, Points):
        out["type"] = "points"
        parts.append(body.points(item.points, _rgb(st.color, item.color), _ps(st.pointsize or item.pointsize)))
    elif isinstance(item, Lines):
        out["type"] = "lines"
        seg = [_segments(L) for L in item.lines]
        seg = np.concatenate([_shell._lift(s) for s in seg]) if seg else np.zeros((0, 3))
        parts.append(body.lines(seg, _rgb(st.color, item.color), _lw(st, item.linewidth)))
    elif isinstance(item, Folded):
        # the cells' edges in red: lines cost a browser far less than
        # translucent faces, which pile up where thousands of cells fold
        out["type"] = "folded"
        if len(item.corners):
            edges = np.array([(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4), (0, 4), (1, 5), (2, 6), (3, 7)])
            seg = item.corners[:, edges, :].reshape(-1, 3)
            parts.append(body.lines(seg, _rgb(st.color, "red"), _lw(st, 1.5)))
    else:
        raise TypeError(f"cannot draw a {type(item).__name__}; add splines, meshes, Lattice, Points or Lines")
    return out


class Folded:
    """The knot-span cells of a solid where it folds (``det J`` changes sign
    inside), each drawn as the edges of the hexahedron of its 8 corners: the
    editor shows them in red. ``cells`` are :class:`bsolid.analysis.Cell`."""

    def __init__(self, solid, cells):
        b = np.array([c.bounds for c in cells], dtype=float).reshape(-1, 3, 2)
        # VTK's corner order: (0,0,0) (1,0,0) (1,1,0) (0,1,0), then the same at w's upper end
        order = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]])
        params = np.take_along_axis(b[:, None, :, :], order[None, :, :, None], axis=3)[..., 0]
        self.corners = solid.evaluate(params.reshape(-1, 3)).reshape(-1, 8, 3) if len(b) else np.zeros((0, 8, 3))


def _lattice(body, lat):
    """A lattice as one lines part per direction (its colour) and the points:
    every row of the net along each index direction, all at once."""
    p = np.asarray(lat.points, dtype=float)
    nd = p.ndim - 1
    by_color = {}
    for axis in range(nd):
        q = np.moveaxis(p, axis, -2)
        if q.shape[-2] < 2:
            continue
        seg = np.stack([q[..., :-1, :], q[..., 1:, :]], axis=-2).reshape(-1, p.shape[-1])
        color = lat.colors[axis] if nd == 3 else lat.colors[axis + 3 - nd]
        by_color.setdefault(str(color), (color, []))[1].append(seg)
    parts = [body.lines(np.concatenate(segs), _rgb(color, None), lat.linewidth * PX_PER_PT) for color, segs in by_color.values()]
    parts.append(body.points(p.reshape(-1, p.shape[-1]), _rgb(lat.point_color, None), _ps(lat.pointsize)))
    return parts


def scene_of(obj):
    """A scene for anything a scene draws: a Scene itself, or one item in a
    new default scene."""
    from ..plot import Scene

    return obj if isinstance(obj, Scene) else Scene().add(obj)


def encode(scene, *, compress=True, edit=None) -> bytes:
    """The BSV1 blob of a scene (or of one item), gzip-compressed by default.

    ``edit`` (the editor's): the index of the scene's item that is edited, a
    solid; the manifest then describes its exact net (docs/edit-protocol.md)."""
    scene = scene_of(scene)
    body = _Body()
    fields = _Fields(body)
    items = []
    for k, (item, st, opt) in enumerate(scene.items):
        items.append(_item(body, fields, item, st, opt, k))
    if not items:
        raise ValueError("the scene is empty: add at least one item")
    extra = {}
    if edit is not None:
        s = scene.items[edit][0]
        n = s.control_points.shape[:-1]
        w = s.weights if s.weights is not None else np.ones(n)
        extra["edit"] = {"item": int(edit), "shape": list(n), "points": body.add(s.control_points.reshape(-1, s.dim), np.float64),
                         "weights": body.add(np.asarray(w).reshape(-1), np.float64), "rational": bool(s.rational),
                         "degree": list(s.degree), "domain": [list(map(float, d)) for d in s.domain]}
    lo, hi = body.lo, body.hi
    if not np.all(np.isfinite(lo)):
        lo = hi = np.zeros(3)
    manifest = {
        "scene": {"view_point": list(scene.view_point), "boxed": scene.boxed, "axes": scene.axes, "image_size": list(scene.image_size),
                  "lighting": scene.lighting, "title": scene.title, "bounds": [lo.tolist(), hi.tolist()]},
        "buffers": body.buffers, "fields": fields.fields, "items": items, **extra,
    }
    js = json.dumps(manifest, separators=(",", ":"), allow_nan=False).encode()
    js += b" " * ((4 - len(js)) % 8)  # 12 + J a multiple of 8: the body's float64 buffers are aligned in the blob
    blob = MAGIC + struct.pack("<II", VERSION, len(js)) + js + b"".join(body.chunks)
    # mtime=0: the same scene gives the same bytes
    return gzip.compress(blob, compresslevel=6, mtime=0) if compress else blob


def decode(blob):
    """The manifest and the arrays of a blob (the inverse of :func:`encode`,
    for tests and tools; the page has its own decoder)."""
    if blob[:2] == b"\x1f\x8b":
        blob = gzip.decompress(blob)
    if blob[:4] != MAGIC:
        raise ValueError(f"not a BSV1 blob (magic {blob[:4]!r})")
    version, n = struct.unpack("<II", blob[4:12])
    if version != VERSION:
        raise ValueError(f"BSV1 version {version} is not supported (this is version {VERSION})")
    manifest = json.loads(blob[12:12 + n])
    body = memoryview(blob)[12 + n:]
    arrays = []
    for b in manifest["buffers"]:
        a = np.frombuffer(body[b["offset"]: b["offset"] + b["length"]], dtype=_DTYPES[b["dtype"]]).reshape(b["shape"])
        arrays.append(a)
    return manifest, arrays
