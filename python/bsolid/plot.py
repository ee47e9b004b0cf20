"""Static pictures with matplotlib (headless, pip only): scenes of splines,
meshes, control lattices, points and lines, seen from a Mathematica-style
``view_point``, saved as PNG, SVG or PDF.

All faces of a scene go into one depth-sorted collection, so transparent
faces are drawn back to front across items; lines lying on faces are sorted
with them (nudged a hair toward the viewer), so an opaque solid hides its own
back lines.

>>> import bsolid
>>> from bsolid import plot, paper
>>> scene = plot.Scene(view_point=paper.VIEW_POINT)
>>> scene.add(plot.Lattice(paper.first_example())).add(paper.first_example(), color="yellow", opacity=0.2)
Scene(2 items, view_point=(3.0, -1.6, 0.8))
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass

import numpy as np

from ._shell import _lift, field_name, field_range, field_values, knot_lines, mesh_field, solid_shell, surface_sheet
from .mesh import HexMesh, QuadMesh, TriangleMesh, HEX_FACES
from .splines import BSplineCurve, BSplineSolid, BSplineSurface

__all__ = ["Style", "Lattice", "Points", "Lines", "Scene", "plot_basis", "plot_tensor_basis"]

#: Mathematica's default plot blue, RGBColor[0.36841, 0.50677, 0.70979].
MMA_BLUE = (0.36841, 0.50677, 0.70979)
#: The default colour of solids and surfaces (a warm gold).
GOLD = (1.0, 0.82, 0.36)


#: The longest side of a picture in pixels (matplotlib's own limit is 2^16).
MAX_IMAGE_SIDE = 1 << 15


def _check_image(image_size, scale, name):
    """Refuse a picture above MAX_IMAGE_SIDE per side or whose RGBA buffer is
    above the size limit of bsolid.set_limits, naming ``name``."""
    from ._limits import limits

    w, h = (float(x) * scale for x in image_size)
    if not (w <= MAX_IMAGE_SIDE and h <= MAX_IMAGE_SIDE):
        raise ValueError(f"{name}: a picture of {w:.0f} x {h:.0f} pixels exceeds {MAX_IMAGE_SIDE} pixels per side")
    need = 4 * w * h
    if need > limits()["max_bytes"]:
        raise ValueError(f"{name}: a picture of {w:.0f} x {h:.0f} pixels would need {need:.0f} bytes, above the limit of {limits()['max_bytes']} bytes")


#: The shortest side of a picture in pixels.
MIN_IMAGE_SIDE = 16


def checked_view_point(view_point) -> tuple:
    """A ViewPoint as 3 floats: finite, not all zero (the rule of :class:`Scene`
    and of the command line's ``--view-point``)."""
    vp = np.asarray(view_point, dtype=float)
    if vp.shape != (3,) or not np.isfinite(vp).all() or not np.any(vp):
        raise ValueError(f"view_point must be 3 finite numbers, not all zero, got {view_point!r}")
    return tuple(float(x) for x in vp)


def checked_image_size(image_size) -> tuple:
    """An image size as 2 ints, each at least :data:`MIN_IMAGE_SIDE` and the
    picture within :data:`MAX_IMAGE_SIDE` and the size limit (the rule of
    :class:`Scene` and of the command line's ``--size``)."""
    size = tuple(image_size)
    if len(size) != 2:
        raise ValueError(f"image_size must be 2 numbers (width, height), got {image_size!r}")
    w, h = size
    if not (w >= MIN_IMAGE_SIDE and h >= MIN_IMAGE_SIDE):
        raise ValueError(f"image_size must be at least {MIN_IMAGE_SIDE} x {MIN_IMAGE_SIDE} pixels, got {image_size!r}")
    _check_image((w, h), 1.0, "image_size")
    return int(w), int(h)


class _Value:
    """The base of the frozen dataclasses a scene is made of: immutable like
    the splines (assigning an attribute is a ``FrozenInstanceError``, an
    ``AttributeError``); ``styled(**kw)`` returns a changed copy."""

    __slots__ = ()

    def styled(self, **kw):
        """A copy with some options changed."""
        names = [f.name for f in dataclasses.fields(self)]
        unknown = set(kw) - set(names)
        if unknown:
            raise TypeError(f"unknown {type(self).__name__.lower()} option(s) {sorted(unknown)}; use {', '.join(names)}")
        return dataclasses.replace(self, **kw)


@dataclass(frozen=True)
class Style(_Value):
    """How an item is drawn: face ``color`` and ``opacity``, ``edgecolor`` and
    ``linewidth`` of its lines, ``pointsize`` of its points (None: the item's default)."""

    color: object = None
    opacity: float = 1.0
    edgecolor: object = None
    linewidth: float | None = None
    pointsize: float | None = None


def _frozen_points(points):
    a = np.array(points, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Lattice(_Value):
    """The control lattice, the paper's ``Meshing``: grey points and thick lines
    along each index direction, red along w, green along v, blue along u.

    ``Lattice(spline_or_points, point_color=..., colors=(u, v, w), linewidth=..., pointsize=...)``
    accepts a spline (its control points) or a grid of points of shape
    (n1, [n2, [n3,]] dim). ``styled(**kw)`` returns a restyled copy."""

    points: np.ndarray
    point_color: object = "0.5"
    colors: tuple = ("blue", "green", "red")
    linewidth: float = 2.0
    pointsize: float = 30.0

    def __post_init__(self):
        src = self.points
        pts = src.control_points if hasattr(src, "control_points") else src
        object.__setattr__(self, "points", _frozen_points(pts))
        object.__setattr__(self, "colors", tuple(self.colors))

    def polylines(self):
        """``(color, polyline)`` pairs: every row of the net along each index direction."""
        p = self.points
        nd = p.ndim - 1
        out = []
        for axis in range(nd):
            moved = np.moveaxis(p, axis, -2).reshape(-1, p.shape[axis], p.shape[-1])
            out += [(self.colors[axis] if nd == 3 else self.colors[axis + 3 - nd], line) for line in moved]
        return out


@dataclass(frozen=True, eq=False)
class Points(_Value):
    """Points to draw: ``Points(xyz, color="red", pointsize=20)``."""

    points: np.ndarray
    color: object = "red"
    pointsize: float = 20.0

    def __post_init__(self):
        object.__setattr__(self, "points", _frozen_points(np.asarray(self.points, dtype=float).reshape(-1, np.shape(self.points)[-1])))


@dataclass(frozen=True, eq=False)
class Lines(_Value):
    """Polylines to draw: ``Lines([line, ...], color="0.3", linewidth=1)``; one array or a list."""

    lines: tuple
    color: object = "0.3"
    linewidth: float = 1.0

    def __post_init__(self):
        arr = self.lines if isinstance(self.lines, (list, tuple)) else [self.lines]
        object.__setattr__(self, "lines", tuple(_frozen_points(a) for a in arr))


def _rgba(color, alpha=1.0):
    from matplotlib.colors import to_rgba

    r, g, b, a = to_rgba(color)
    return np.array([r, g, b, a * alpha])


class Scene:
    """Several items, each with its style, drawn in one picture.

    Parameters
    ----------
    view_point : (x, y, z)
        Mathematica's ViewPoint: where the viewer stands, relative to the
        centre of the bounding box in units of its longest side. Default
        ``(1.3, -2.4, 2)`` as in Mathematica.
    boxed : bool
        Mathematica's Boxed: draw the bounding box edges.
    axes : bool
        Draw axes with ticks.
    image_size : (width, height) in pixels.
    lighting : bool
        Shade faces by their normals (two lights); False draws flat colours.
    """

    def __init__(self, *items, view_point=(1.3, -2.4, 2.0), boxed=True, axes=False, image_size=(720, 560), lighting=True, title=None, dpi=100):
        vp = checked_view_point(view_point)
        w, h = checked_image_size(image_size)
        if not (isinstance(dpi, (int, float)) and math.isfinite(dpi) and dpi > 0):
            raise ValueError(f"dpi must be a positive finite number, got {dpi!r}")
        object.__setattr__(self, "view_point", vp)
        object.__setattr__(self, "boxed", bool(boxed))
        object.__setattr__(self, "axes", bool(axes))
        object.__setattr__(self, "image_size", (int(w), int(h)))
        object.__setattr__(self, "lighting", bool(lighting))
        object.__setattr__(self, "title", title)
        object.__setattr__(self, "dpi", dpi)
        object.__setattr__(self, "items", tuple(self._entry(it) for it in items))

    __slots__ = ("view_point", "boxed", "axes", "image_size", "lighting", "title", "dpi", "items")

    def __setattr__(self, name, value):
        raise AttributeError("Scene is immutable; add() returns a new scene")

    __delattr__ = __setattr__

    def _repr_mimebundle_(self, include=None, exclude=None):
        """In a notebook: an interactive 3-D view (extra ``bsolid[jupyter]``),
        and the still picture (PNG) where scripts do not run."""
        from .viewer.notebook import mimebundle

        return mimebundle(self, include, exclude)

    def __repr__(self):
        return f"Scene({len(self.items)} items, view_point={self.view_point})"

    @staticmethod
    def _entry(item, *, cells=False, net=None, polygon=None, plot_points=None, knot_lines=True, field=None, colormap=None, name=None, **style):
        # a triangle mesh given as a trimesh.Trimesh or a (points, triangles) pair: a TriangleMesh (checked, copied)
        if isinstance(item, tuple) and len(item) == 2:
            item = TriangleMesh(*item)
        elif type(item).__name__ == "Trimesh" and hasattr(item, "vertices") and hasattr(item, "faces"):
            item = TriangleMesh(np.asarray(item.vertices), np.asarray(item.faces))
        if field is not None and not (isinstance(field, str) or callable(field) or isinstance(field, (np.ndarray, list, tuple))):
            raise TypeError(f"field must be 'det_J', a callable of points or an array of point values, got {type(field).__name__}")
        if isinstance(field, str) and field != "det_J" and not hasattr(item, "point_data"):
            raise ValueError(f"field must be 'det_J' or a callable of points for a spline, got {field!r}")
        if colormap is not None:
            import matplotlib

            if colormap not in matplotlib.colormaps:
                raise ValueError(f"colormap must be a matplotlib colormap name (such as 'viridis'), got {colormap!r}")
        if name is not None and not isinstance(name, str):
            raise TypeError(f"name must be a string, got {type(name).__name__}")
        opt = dict(cells=cells, net=net, polygon=polygon, plot_points=plot_points, knot_lines=knot_lines, field=field, colormap=colormap, name=name)
        return (item, Style().styled(**style), opt)

    def add(self, item, *, cells=False, net=None, polygon=None, plot_points=None, knot_lines=True, field=None, colormap=None, name=None,
            **style) -> "Scene":
        """A new scene with one more item, drawn with its style (``color``,
        ``opacity``, ``edgecolor``, ``linewidth``, ``pointsize``); this one is
        unchanged, so chain the calls or reassign: ``scene = scene.add(x)``.

        Options: ``cells=True`` draws every cell of a solid or hex mesh (the
        paper's MakePolyhedrons look) instead of the boundary; ``net`` /
        ``polygon`` draw a surface's control net / a curve's control polygon
        (default on); ``plot_points`` as for ``mesh``; ``knot_lines`` draws a
        solid's knot lines as edges.

        ``field`` colours the item by a point field, ``"det_J"`` or a
        callable of points (N, 3) -> (N,) values (for a mesh also an array of
        its point values or the name of its point data), with ``colormap``
        (a matplotlib name, default ``"viridis"``) and a colour bar, in the
        still pictures (each face the colour of its vertices' mean value) and
        in the interactive view (``save("x.html")``, notebooks, ``bsolid
        view``); ``name`` labels the item in the page's list."""
        entry = self._entry(item, cells=cells, net=net, polygon=polygon, plot_points=plot_points, knot_lines=knot_lines, field=field,
                            colormap=colormap, name=name, **style)
        new = object.__new__(Scene)
        for name in Scene.__slots__:
            object.__setattr__(new, name, getattr(self, name))
        object.__setattr__(new, "items", self.items + (entry,))
        return new

    # ----- collecting primitives ------------------------------------------
    def _primitives(self, bars=None):
        """Face groups ``(F (K, nv, 3), rgba (4,) or one per face (K, 4), edge
        rgba or None)``, line groups ``(segments (S, 2, 3), rgba, width)`` and
        point groups; the colour bars of items with a ``field`` are appended to
        ``bars`` as ``(label, lo, hi, colormap)``."""
        import matplotlib

        faces, lines, points = [], [], []
        bars = [] if bars is None else bars

        def add_faces(P, polys, st, default_color, edge=None, values=None, scale=None):
            polys = np.asarray(polys)
            if len(polys) == 0:
                return
            col = _rgba(st.color if st.color is not None else default_color, st.opacity)
            if values is not None:
                # each face the colour of its vertices' mean value; no value grey
                lo, hi, cmap = scale
                fv = np.asarray(values, dtype=float)[polys].mean(axis=1)
                t = (fv - lo) / (hi - lo) if hi > lo else np.full(len(fv), 0.5)
                col = np.asarray(matplotlib.colormaps[cmap](np.clip(np.nan_to_num(t, nan=0.0), 0, 1)), dtype=float)
                col[~np.isfinite(fv), :3] = 0.6
                col[:, 3] = st.opacity
            ec = st.edgecolor if st.edgecolor is not None else edge
            faces.append((_lift(P)[polys], col, None if ec is None else _rgba(ec, max(st.opacity, 0.35))))

        def painted(values_list, opt):
            lo, hi = field_range(values_list)
            cmap = opt["colormap"] or "viridis"
            bars.append((field_name(opt["field"]), lo, hi, cmap))
            return lo, hi, cmap

        def add_line(L, color, width):
            L = _lift(L)
            if len(L) >= 2:
                lines.append((np.stack([L[:-1], L[1:]], axis=1), _rgba(color), width))

        def add_points(P, color, size):
            points.append((_lift(P), _rgba(color), size))

        for item, st, opt in self.items:
            field = opt["field"]
            if isinstance(item, BSplineSolid):
                if opt["cells"]:
                    self._hex_cells(item.mesh(opt["plot_points"]), st, add_faces, MMA_BLUE, field, painted, opt)
                else:
                    # the faces of the boundary sampled directly (plot points squared,
                    # never a hex mesh); a folded solid (like the paper's first
                    # example, symmetric in v and w) still shows all of them
                    sheets = solid_shell(item, opt["plot_points"], None if opt["plot_points"] is not None else 12)
                    vals = [None] * len(sheets)
                    scale = None
                    if field is not None and sheets:
                        vals = [field_values(field, item, sh.params.reshape(-1, 3), sh.points.reshape(-1, 3),
                                             sh.det.ravel() if item.dim == 3 else None) for sh in sheets]
                        scale = painted(vals, opt)
                    for sh, v in zip(sheets, vals):
                        add_faces(sh.points.reshape(-1, 3), sh.triangles, st, GOLD, values=v, scale=scale)
                    if not sheets:  # collapsed to a line or a point: its corners
                        add_points(item.evaluate(np.array(np.meshgrid(*item.domain, indexing="ij")).reshape(3, -1).T), st.color or GOLD, st.pointsize or 25)
                    if opt["knot_lines"]:
                        for c, _ in knot_lines(item, sheets):
                            add_line(c, st.edgecolor or "0.25", st.linewidth or 0.6)
            elif isinstance(item, HexMesh):
                if opt["cells"]:
                    self._hex_cells(item, st, add_faces, MMA_BLUE, field, painted, opt)
                else:
                    v = mesh_field(field, item) if field is not None else None
                    add_faces(item.points, item.boundary(triangles=True), st, GOLD, edge=st.edgecolor, values=v,
                              scale=None if v is None else painted([v], opt))
            elif isinstance(item, BSplineSurface):
                sh = surface_sheet(item, opt["plot_points"], None if opt["plot_points"] is not None else 12)
                v = None if field is None else field_values(field, item, sh.params.reshape(-1, 2), sh.points.reshape(-1, 3), None)
                add_faces(sh.points.reshape(-1, 3), sh.triangles, st, GOLD if item.dim == 3 else MMA_BLUE, values=v,
                          scale=None if v is None else painted([v], opt))
                for c, _ in knot_lines(item):
                    add_line(c, st.edgecolor or "0.25", st.linewidth or 0.6)
                if opt["net"] is None or opt["net"]:
                    lat = Lattice(item).styled(colors=("0.45",) * 3, point_color="red", linewidth=1.0, pointsize=18)
                    self._lattice(lat, add_line, add_points)
            elif isinstance(item, (QuadMesh, TriangleMesh)):
                v = mesh_field(field, item) if field is not None else None
                scale = None if v is None else painted([v], opt)
                if isinstance(item, QuadMesh) and st.edgecolor is not None:
                    add_faces(item.points, item.cells, st, MMA_BLUE, edge=st.edgecolor, values=v, scale=scale)
                else:
                    add_faces(item.points, item.triangles(), st, MMA_BLUE, edge=st.edgecolor, values=v, scale=scale)
            elif isinstance(item, BSplineCurve):
                add_line(item.sample(opt["plot_points"], per_span=None if opt["plot_points"] else 16), st.color or MMA_BLUE, st.linewidth or 2.0)
                if opt["polygon"] is None or opt["polygon"]:
                    add_line(item.control_points, "green", 1.0)
                    add_points(item.control_points, "red", st.pointsize or 25)
            elif isinstance(item, Lattice):
                self._lattice(item, add_line, add_points)
            elif isinstance(item, Points):
                add_points(item.points, st.color or item.color, st.pointsize or item.pointsize)
            elif isinstance(item, Lines):
                for L in item.lines:
                    add_line(L, st.color or item.color, st.linewidth or item.linewidth)
            else:
                raise TypeError(f"cannot draw a {type(item).__name__}; add splines, meshes, Lattice, Points or Lines")
        return faces, lines, points

    @staticmethod
    def _hex_cells(m, st, add_faces, edge, field, painted, opt):
        f = m.cells[:, HEX_FACES].reshape(-1, 4)
        v = mesh_field(field, m) if field is not None else None
        add_faces(m.points, f, st, "white", edge=st.edgecolor or edge, values=v, scale=None if v is None else painted([v], opt))

    @staticmethod
    def _lattice(lat, add_line, add_points):
        for color, L in lat.polylines():
            add_line(L, color, lat.linewidth)
        add_points(lat.points.reshape(-1, lat.points.shape[-1]), lat.point_color, lat.pointsize)

    # ----- drawing --------------------------------------------------------
    def _is_planar(self, faces, lines, points):
        zs = [F[..., 2] for F, _, _ in faces] + [S[..., 2] for S, _, _ in lines] + [P[:, 2] for P, _, _ in points]
        return all(np.all(z == 0) for z in zs)

    def figure(self):
        """Render to a new matplotlib Figure (not shown)."""
        from matplotlib.figure import Figure

        bars = []
        faces, lines, points = self._primitives(bars)
        fig = Figure(figsize=(self.image_size[0] / self.dpi, self.image_size[1] / self.dpi), dpi=self.dpi)
        fig.patch.set_facecolor("white")
        allp = [F.reshape(-1, 3) for F, _, _ in faces] + [S.reshape(-1, 3) for S, _, _ in lines] + [P for P, _, _ in points]
        if not allp:
            raise ValueError("the scene is empty: add at least one item")
        allp = np.concatenate(allp)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        # colour bars take a strip at the right
        width = 1.0 - min(0.1 * len(bars), 0.3) - (0.04 if bars else 0.0)
        if self._is_planar(faces, lines, points):
            self._draw_2d(fig, faces, lines, points, lo, hi, width)
        else:
            self._draw_3d(fig, faces, lines, points, lo, hi, width)
        self._colour_bars(fig, bars, width)
        if self.title:
            fig.suptitle(self.title)
        return fig

    @staticmethod
    def _colour_bars(fig, bars, width):
        """One colour bar per field, side by side right of the picture."""
        import matplotlib
        from matplotlib.cm import ScalarMappable
        from matplotlib.colors import Normalize

        # the strip right of the picture (at most 0.3 of the width) shared out
        each = (1.0 - width - 0.02) / max(len(bars), 1)
        for k, (label, lo, hi, cmap) in enumerate(bars):
            cax = fig.add_axes([width + 0.02 + each * k, 0.15, min(0.022, 0.3 * each), 0.7])
            norm = Normalize(lo, hi) if hi > lo else Normalize(lo - 0.5, hi + 0.5)
            cb = fig.colorbar(ScalarMappable(norm=norm, cmap=matplotlib.colormaps[cmap]), cax=cax)
            cb.set_label(label, fontsize=9)
            cb.ax.tick_params(labelsize=7)

    def _draw_2d(self, fig, faces, lines, points, lo, hi, width=1.0):
        from matplotlib.collections import LineCollection, PolyCollection

        ax = fig.add_axes([0.04 * width, 0.04, 0.92 * width, 0.92])
        for F, c, e in faces:
            fc = c if np.ndim(c) == 2 else [c]
            ax.add_collection(PolyCollection(list(F[..., :2]), facecolors=fc, edgecolors=[e if e is not None else "none"], linewidths=0.6))
        for S, c, w in lines:
            ax.add_collection(LineCollection(list(S[..., :2]), colors=[c], linewidths=w))
        for P, c, sz in points:
            ax.scatter(P[:, 0], P[:, 1], s=sz, color=[c], zorder=5)
        pad = 0.05 * max(hi[0] - lo[0], hi[1] - lo[1], 1e-9)
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
        ax.set_aspect("equal")
        if not self.axes:
            ax.set_xticks([])
            ax.set_yticks([])
        if not self.boxed:
            for sp in ax.spines.values():
                sp.set_visible(False)

    def _camera(self, lo, hi):
        """Mathematica's camera: the box scaled so its longest side is 1, the
        eye at ``view_point`` in those units from the box centre, looking at
        the centre, z up (ViewVertical {0, 0, 1})."""
        centre = (lo + hi) / 2
        size = float(np.max(hi - lo)) or 1.0
        eye = centre + np.asarray(self.view_point) * size
        f = centre - eye
        f /= np.linalg.norm(f)
        up = np.array([0.0, 0.0, 1.0])
        if abs(f @ up) > 0.999:
            up = np.array([0.0, 1.0, 0.0])
        r = np.cross(f, up)
        r /= np.linalg.norm(r)
        u = np.cross(r, f)
        return eye, f, r, u

    def _draw_3d(self, fig, faces, lines, points, lo, hi, width=1.0):
        from matplotlib.collections import PolyCollection

        eye, f, r, u = self._camera(lo, hi)
        size = float(np.max(hi - lo)) or 1.0

        def project(P):
            d = P - eye
            z = d @ f
            z = np.where(z > 1e-9 * size, z, 1e-9 * size)
            return np.stack([(d @ r) / z, (d @ u) / z], axis=-1), z

        polys, depth, fc, ec, lw = [], [], [], [], []
        for F, c, e in faces:
            xy, z = project(F)
            n = len(F)
            shade = self._shade(F, -f) if self.lighting else np.ones(n)
            cols = np.array(c, dtype=float) if np.ndim(c) == 2 else np.tile(c, (n, 1))
            cols[:, :3] = np.clip(cols[:, :3] * shade[:, None], 0, 1)
            polys.append(xy)
            depth.append(z.mean(axis=1))
            fc.append(cols)
            if e is not None:
                ec.append(np.tile(e, (n, 1)))
                lw.append(np.full(n, 0.5))
            elif np.min(np.asarray(c)[..., 3]) >= 0.999:  # opaque: a hairline of the face colour hides seams
                ec.append(cols)
                lw.append(np.full(n, 0.3))
            else:
                ec.append(np.zeros((n, 4)))
                lw.append(np.zeros(n))
        segs = list(lines)
        if self.boxed:
            corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
            box = np.array([[corners[i], corners[j]] for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1])
            segs.append((box, _rgba("0.6"), 0.8))
        for g, (S, c, w) in enumerate(segs):
            # lines lying on a face are drawn after it; the box is not nudged
            nudge = 0.0 if (self.boxed and g == len(segs) - 1) else 0.02 * size
            # long segments are split so that the depth sort is right along them
            k = np.clip(np.ceil(np.linalg.norm(S[:, 1] - S[:, 0], axis=1) / (size / 40)), 1, 64).astype(int)
            if k.max() > 1:
                parts = []
                for seg, kk in zip(S, k):
                    t = np.linspace(0, 1, kk + 1)[:, None]
                    pts = seg[0] + (seg[1] - seg[0]) * t
                    parts.append(np.stack([pts[:-1], pts[1:]], axis=1))
                S = np.concatenate(parts)
            xy, z = project(S)
            n = len(S)
            polys.append(xy)
            depth.append(z.mean(axis=1) - nudge)
            fc.append(np.zeros((n, 4)))
            ec.append(np.tile(c, (n, 1)))
            lw.append(np.full(n, w))
        ax = fig.add_axes([0, 0, width, 1])
        allxy = []
        if polys:
            # One (N, M, 2) array for all polygons and segments, the shorter ones
            # padded by repeating their last vertex (same fill and outline): the
            # form matplotlib turns into paths without a Python loop per polygon.
            m = max(xy.shape[1] for xy in polys)
            polys = np.concatenate([np.concatenate([xy, np.repeat(xy[:, -1:], m - xy.shape[1], axis=1)], axis=1) for xy in polys])
            order = np.argsort(-np.concatenate(depth), kind="stable")
            fcs, ecs, lws = np.concatenate(fc)[order], np.concatenate(ec)[order], np.concatenate(lw)[order]
            ax.add_collection(PolyCollection(polys[order], facecolors=fcs, edgecolors=ecs, linewidths=lws, closed=True))
            allxy.append(polys.reshape(-1, 2))
        for P, c, sz in points:
            xy, _ = project(P)
            ax.scatter(xy[:, 0], xy[:, 1], s=sz, color=[c], zorder=5, edgecolors="none")
            allxy.append(xy)
        allxy = np.concatenate(allxy)
        xlo, ylo = allxy.min(axis=0)
        xhi, yhi = allxy.max(axis=0)
        # fit the picture to the image with a margin, equal scale: nothing clipped
        w, h = self.image_size
        w = w * width
        cx, cy = (xlo + xhi) / 2, (ylo + yhi) / 2
        half = 0.54 * max((xhi - xlo), (yhi - ylo) * w / h)
        # a solid collapsed to a point still gets a view (a zero width makes
        # matplotlib warn, in several lines, and choose one itself)
        half = max(half, 1e-9 * max(abs(cx), abs(cy))) or 1.0
        ax.set_xlim(cx - half, cx + half)
        ax.set_ylim(cy - half * h / w, cy + half * h / w)
        ax.set_axis_off()
        if self.axes:
            self._axes_triad(ax, project, lo, hi)

    @staticmethod
    def _axes_triad(ax, project, lo, hi):
        """Axes with tick labels along three box edges."""
        for axis, name in enumerate("xyz"):
            a = lo.copy()
            b = lo.copy()
            b[axis] = hi[axis]
            xy, _ = project(np.array([a, b]))
            ax.plot(xy[:, 0], xy[:, 1], color="0.2", lw=0.8)
            for t in np.linspace(lo[axis], hi[axis], 5):
                q = lo.copy()
                q[axis] = t
                txy, _ = project(q[None])
                ax.text(txy[0, 0], txy[0, 1], f"{t:.3g}", fontsize=7, color="0.25", ha="right", va="top")
            end, _ = project(b[None])
            ax.text(end[0, 0], end[0, 1], f" {name}", fontsize=9, color="0.1")

    @staticmethod
    def _shade(F, d_view):
        """Brightness of faces (K, nv, 3): two-sided Lambert shading with a
        headlight from the viewer and a key light from the upper left, over an
        ambient term."""
        key = d_view + np.array([-0.4, 0.3, 0.9])
        key /= np.linalg.norm(key)
        if F.shape[1] < 3:
            return np.ones(len(F))
        n = np.cross(F[:, 1] - F[:, 0], F[:, 2] - F[:, 0])
        if F.shape[1] == 4:
            n = n + np.cross(F[:, 2] - F[:, 0], F[:, 3] - F[:, 0])
        nn = np.linalg.norm(n, axis=1)
        ok = nn > 0
        n[ok] /= nn[ok, None]
        k = 0.5 + 0.3 * np.abs(n @ d_view) + 0.3 * np.abs(n @ key)
        k[~ok] = 1.0
        return np.minimum(k, 1.1)

    def save(self, path, dpi=None, backend="matplotlib"):
        """Render and write ``path`` (``.png``, ``.svg`` or ``.pdf``) atomically
        and reproducibly: the same scene gives the same bytes. Returns ``path``.

        ``.html`` writes the interactive view instead: one self-contained file
        (the viewer and the geometry) that opens offline (:mod:`bsolid.viewer`).

        ``backend="pyvista"`` renders PNG with VTK instead (extra ``bsolid[vtk]``;
        headless it needs an X server such as Xvfb): smoother shading, with depth
        peeling and multisampling off so that translucent faces do not vanish."""
        from ._files import save_figure

        ext = os.path.splitext(str(path))[1].lower()
        if ext in (".html", ".htm"):
            if backend != "matplotlib" or dpi is not None:
                raise ValueError("an .html view takes neither dpi nor backend: it is interactive")
            from .viewer import save_html

            return save_html(path, self)
        if ext not in (".png", ".svg", ".pdf"):
            raise ValueError(f"path must end in .png, .svg, .pdf or .html, got {str(path)!r}")
        if backend == "pyvista":
            if ext != ".png":
                raise ValueError(f"the pyvista backend writes .png only, got {str(path)!r}")
            self._save_pyvista(path)
        elif backend == "matplotlib":
            if dpi is not None and not (isinstance(dpi, (int, float)) and math.isfinite(dpi) and dpi > 0):
                raise ValueError(f"dpi must be a positive finite number, got {dpi!r}")
            _check_image(self.image_size, (dpi or self.dpi) / self.dpi, "dpi" if dpi else "image_size")
            save_figure(self.figure(), path, dpi=dpi or self.dpi)
        else:
            raise ValueError(f"backend must be 'matplotlib' or 'pyvista', got {backend!r}")
        return path

    def _save_pyvista(self, path):
        from ._extras import require
        from ._files import atomic_write

        pv = require("pyvista", "vtk", "Scene.save(backend='pyvista')")

        faces, lines, points = self._primitives()
        pl = pv.Plotter(off_screen=True, window_size=list(self.image_size))
        pl.set_background("white")
        # translucent faces need depth peeling, which multisampling defeats
        pl.disable_anti_aliasing()
        pl.enable_depth_peeling(number_of_peels=12, occlusion_ratio=0.0)
        for F, c, e in faces:
            n, nv = F.shape[0], F.shape[1]
            mesh = pv.PolyData(F.reshape(-1, 3), np.column_stack([np.full(n, nv), np.arange(n * nv).reshape(n, nv)]).ravel())
            edges = dict(smooth_shading=e is None, show_edges=e is not None, edge_color=None if e is None else e[:3], specular=0.2)
            if np.ndim(c) == 2:  # a field: one colour per face (no colour bar in this backend)
                mesh.cell_data["rgb"] = (np.asarray(c)[:, :3] * 255 + 0.5).astype(np.uint8)
                pl.add_mesh(mesh, scalars="rgb", rgb=True, opacity=float(np.min(np.asarray(c)[:, 3])), **edges)
            else:
                pl.add_mesh(mesh.clean(), color=c[:3], opacity=float(c[3]), **edges)
        for S, c, w in lines:
            pts = S.reshape(-1, 3)
            cells = np.column_stack([np.full(len(S), 2), np.arange(2 * len(S)).reshape(-1, 2)]).ravel()
            pl.add_mesh(pv.PolyData(pts, lines=cells), color=c[:3], line_width=max(1.0, 1.5 * w))
        for P, c, sz in points:
            pl.add_points(P, color=c[:3], point_size=max(2.0, np.sqrt(sz) * 1.6), render_points_as_spheres=True)
        allp = np.concatenate([F.reshape(-1, 3) for F, _, _ in faces] + [S.reshape(-1, 3) for S, _, _ in lines] + [P for P, _, _ in points])
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        if self.boxed:
            pl.add_mesh(pv.Box(bounds=(lo[0], hi[0], lo[1], hi[1], lo[2], hi[2])).extract_all_edges(), color="grey")
        eye, f, r, u = self._camera(lo, hi)
        pl.camera_position = [tuple(eye), tuple((lo + hi) / 2), tuple(u)]
        pl.reset_camera()  # keeps the direction, fits the bounds
        pl.camera.zoom(1.35)
        pl.reset_camera_clipping_range()
        img = pl.screenshot(return_img=True)
        pl.close()
        import io

        from matplotlib.image import imsave

        buf = io.BytesIO()
        imsave(buf, img, format="png", metadata={"Software": None})
        atomic_write(path, buf.getvalue())


def plot_basis(degree, knots, index, samples=301, deriv=0, color=MMA_BLUE, image_size=(640, 400), dpi=100):
    """The 2-D plot of basis functions over the knot range (``Plot[BSplineBasis[...]]``).

    ``index`` is one index or a sequence of them (one curve each, in the
    colours of matplotlib's cycle after ``color``). Returns a matplotlib
    Figure, like :func:`plot_tensor_basis`."""
    from matplotlib.figure import Figure

    from ._convert import as_int
    from .splines import basis

    samples = as_int(samples, "samples", minimum=2)
    _check_image(image_size, 1.0, "image_size")
    if samples > MAX_IMAGE_SIDE * 16:
        raise ValueError(f"samples must be at most {MAX_IMAGE_SIDE * 16} for a plot, got {samples}")
    k = np.asarray(knots, dtype=float)
    t = np.linspace(k[0], k[-1], samples)
    idx = np.asarray(index)
    values = basis(degree, k, index, t, deriv=deriv)
    fig = Figure(figsize=(image_size[0] / dpi, image_size[1] / dpi), dpi=dpi)
    ax = fig.add_subplot()
    for j, row in enumerate(np.reshape(values, (-1, len(t)))):
        ax.plot(t, row, color=color if j == 0 else None, lw=2)
    ax.set_xlim(k[0], k[-1])
    ax.grid(alpha=0.25)
    ax.set_xlabel("t")
    shown = f"{int(idx)}" if idx.ndim == 0 else "{" + ", ".join(str(int(i)) for i in idx.ravel()) + "}"
    ax.set_title(f"BSplineBasis[{{{degree}, {{{', '.join(f'{x:g}' for x in k)}}}}}, {shown}, t]", fontsize=10)
    return fig


def plot_tensor_basis(degree, knots, index, samples=41, view_point=(1.3, -2.4, 2.0), image_size=(640, 520)):
    """The tensor-product basis ``N_i(u) N_i(v)`` as a 3-D surface (``Plot3D``).

    Returns a matplotlib Figure, like :func:`plot_basis` (``Scene`` is for
    geometry: splines, meshes, lattices)."""
    from .mesh import make_mesh
    from .splines import basis

    k = np.asarray(knots, dtype=float)
    t = np.linspace(k[0], k[-1], samples)
    n = basis(degree, k, index, t)
    u, v = np.meshgrid(t, t, indexing="ij")
    z = n[:, None] * n[None, :]
    # Plot3D's BoxRatios {1, 1, 0.4}: the height drawn 0.4 of the width
    top = float(z.max()) or 1.0
    grid = np.stack([u, v, z * 0.4 * (k[-1] - k[0]) / top], axis=-1)
    scene = Scene(view_point=view_point, image_size=image_size).add(make_mesh(grid), color=(0.96, 0.78, 0.45), edgecolor=(0.45, 0.35, 0.2, 0.5))
    return scene.figure()

