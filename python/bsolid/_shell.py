"""What a picture of a spline shows: a surface, or a solid's boundary sampled
on its six faces directly, with exact normals from the derivatives.

The cost is that of the faces (plot points squared), never of a hexahedral
mesh of the whole solid (cubed). The still pictures (``bsolid.plot``) and the
interactive viewer (``bsolid.viewer``) both draw this.

Which faces a solid shows (the rules of ``mesh`` and ``make_polyhedrons``,
applied to whole faces):

- none of a closed direction (its two faces are one seam inside the solid);
- none that collapses to a line or a point (a full cylinder's axis, a ball's
  centre): its triangles all vanish;
- neither of two opposite faces that coincide with the solid on both sides of
  them (a clamped full turn): the solid continues across. Two that coincide
  with the solid on the same side (a solid folded onto itself) both show.

Normals are those of the exact tangent planes, ``r_a x r_b``, oriented
outward (by the sign of ``det J`` on the face) and the triangles are wound
counter-clockwise about them. Where one tangent vanishes (a pole, an axis,
a collapsed edge) the normal is its exact limit, from the mixed derivative;
where both do (an apex), the normal a hair (1e-8 of the domain) inside.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_NAMES = "uvw"
#: Points closer than this, relative to the extent of the picture, coincide
#: (the core's ``WELD_RELATIVE``).
WELD_RELATIVE = 1e-10
#: How far inside a face the normal of a degenerate point is taken, relative
#: to each direction's domain.
NUDGE = 1e-8


@dataclass(frozen=True, eq=False)
class Sheet:
    """One sampled face: arrays on its ``(m, n)`` grid of parameters.

    ``side`` is ``(axis, end)`` for a solid's face (``end`` 0 at the low end of
    the domain), None for a surface. ``params`` (m, n, ndir) are the spline's
    parameters, ``points`` and ``normals`` (m, n, 3), ``det`` (m, n) the
    solid's ``det J`` (None for a surface), ``triangles`` (T, 3) indices into
    the flattened grid, counter-clockwise about the normals, without
    degenerate ones."""

    side: tuple | None
    shape: tuple
    params: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    det: np.ndarray | None
    triangles: np.ndarray


def samples(spline, plot_points=None, per_span=None):
    """The sample parameters per direction: ``plot_points`` equally spaced
    (one count or one per direction), by default every knot and a few samples
    per span (``per_span``), as ``mesh`` samples."""
    from ._convert import as_int

    ps = None if per_span is None else as_int(per_span, "per_span", minimum=0)
    return [np.asarray(t, dtype=float) for t in spline._s.sample_parameters(spline._counts(plot_points), ps)]


def _lift(p):
    """Points with 3 coordinates: 2-D points get ``z = 0``."""
    p = np.asarray(p, dtype=float)
    if p.shape[-1] == 3:
        return p
    out = np.zeros(p.shape[:-1] + (3,))
    out[..., : p.shape[-1]] = p
    return out


def _grid_triangles(m, n, flip):
    i, j = np.meshgrid(np.arange(m - 1), np.arange(n - 1), indexing="ij")
    a = (i * n + j).ravel()
    b, c, d = a + n, a + n + 1, a + 1
    t = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return t[:, [0, 2, 1]] if flip else t


def _tolerance(points):
    p = points.reshape(-1, points.shape[-1])
    ext = float(np.max(p.max(axis=0) - p.min(axis=0))) if len(p) else 0.0
    return WELD_RELATIVE * ext + 64 * np.finfo(float).eps * float(np.max(np.abs(p), initial=0.0))


def _nondegenerate(tris, pts, tol):
    q = pts.reshape(-1, 3)
    a, b, c = q[tris[:, 0]], q[tris[:, 1]], q[tris[:, 2]]
    # a triangle with two coincident corners (a collapsed edge) is dropped
    same = lambda x, y: np.all(np.abs(x - y) <= tol, axis=1)  # noqa: E731
    keep = ~(same(a, b) | same(b, c) | same(a, c))
    return tris[keep]


def _unit_normals(spline, params, grids, axes, sign, scale):
    """Unit normals ``sign * (r_a x r_b)`` on a grid (``grids`` the arrays of
    ``evaluate_grid``, ``axes`` the two varying directions), with degenerate
    points re-evaluated a hair inside."""
    nd = spline._NDIR
    dv = []
    for ax in axes:
        order = [0] * nd
        order[ax] = 1
        dv.append(_lift(spline.evaluate_grid(*grids, deriv=order)))
    shape = params.shape[:-1]
    ra, rb = (d.reshape(shape + (3,)) for d in dv)
    n = np.cross(ra, rb) * np.asarray(sign)[..., None]
    mag = np.linalg.norm(n, axis=-1)
    bad = mag <= 1e-9 * scale
    if np.any(bad):
        n[bad] = _limit_normals(spline, params[bad], axes, np.broadcast_to(np.asarray(sign), shape)[bad], scale)
        mag = np.linalg.norm(n, axis=-1)
    ok = mag > 0
    n[ok] /= mag[ok, None]
    n[~ok] = (0.0, 0.0, 1.0)
    return n


def _limit_normals(spline, p, axes, sign, scale):
    """Normals where ``r_a x r_b`` vanishes. On a line where ``r_b = 0`` (a
    pole, an axis: the b-line collapses), ``r_b ~ (a - a0) r_ab`` near it, so
    the normal's limit is ``+-(r_a x r_ab)``, exact; likewise ``+-(r_ab x
    r_b)`` where ``r_a = 0``. Where both vanish (an apex), the normal a hair
    inside the face (``NUDGE`` of each domain)."""
    nd = spline._NDIR
    a, b = axes
    dom = [spline.domain] if nd == 1 else spline.domain

    def der(q, da, db):
        order = [0] * nd
        order[a] += da
        order[b] += db
        return _lift(spline.derivative(q, tuple(order)))

    ra, rb, rab = der(p, 1, 0), der(p, 0, 1), der(p, 1, 1)
    mid = [0.5 * (dom[x][0] + dom[x][1]) for x in range(nd)]
    # which side the face lies on from the degenerate line: +1 above it, -1 below
    side_a = np.where(p[:, a] < mid[a], 1.0, -1.0)
    side_b = np.where(p[:, b] < mid[b], 1.0, -1.0)
    la, lb = np.linalg.norm(ra, axis=1), np.linalg.norm(rb, axis=1)
    n = np.where((lb <= la)[:, None], side_a[:, None] * np.cross(ra, rab), side_b[:, None] * np.cross(rab, rb))
    n *= sign[:, None]
    flat = np.linalg.norm(n, axis=1) <= 1e-9 * scale
    if np.any(flat):
        q = p[flat].copy()
        for ax in axes:
            lo, hi = dom[ax]
            q[:, ax] += np.where(q[:, ax] < mid[ax], 1.0, -1.0) * NUDGE * (hi - lo)
        n[flat] = sign[flat, None] * np.cross(der(q, 1, 0), der(q, 0, 1))
    return n


def surface_sheet(surface, plot_points=None, per_span=None) -> Sheet:
    """A surface sampled on its grid, with exact unit normals ``r_u x r_v``
    (``+z`` for a flat surface in 2-D)."""
    ts = samples(surface, plot_points, per_span)
    m, n = len(ts[0]), len(ts[1])
    params = np.stack(np.meshgrid(*ts, indexing="ij"), axis=-1)
    pts = _lift(surface.evaluate_grid(*ts))
    tol = _tolerance(pts)
    if surface.dim == 2:
        normals = np.broadcast_to(np.array([0.0, 0.0, 1.0]), pts.shape).copy()
    else:
        scale = _derivative_scale(surface, ts)
        normals = _unit_normals(surface, params, ts, (0, 1), 1.0, scale)
    tris = _nondegenerate(_grid_triangles(m, n, False), pts, tol)
    return Sheet(None, (m, n), params, pts, normals, None, tris)


def _derivative_scale(spline, ts):
    """A size of ``|r_a| |r_b|`` on the spline: the squared extent over the
    squared domain lengths (for the relative test of degenerate normals)."""
    pts = spline.control_points.reshape(-1, spline.dim)
    ext = float(np.max(pts.max(axis=0) - pts.min(axis=0))) or 1.0
    spans = [t[-1] - t[0] or 1.0 for t in ts]
    return ext * ext / (max(spans) * max(spans))


def solid_shell(solid, plot_points=None, per_span=None) -> list[Sheet]:
    """The faces of a solid's boundary that a picture shows (see the module
    docstring for which), in the order u0, u1, v0, v1, w0, w1."""
    ts = samples(solid, plot_points, per_span)
    scale = _derivative_scale(solid, ts)
    tol = _tolerance(solid.control_points)
    faces = {}
    for d in range(3):
        if solid.closed[d]:
            continue
        others = tuple(a for a in range(3) if a != d)
        m, n = len(ts[others[0]]), len(ts[others[1]])
        for end in (0, 1):
            grids = list(ts)
            grids[d] = np.array([solid.domain[d][end]])
            params = np.stack(np.meshgrid(*grids, indexing="ij"), axis=-1).reshape(m, n, 3)
            pts = solid.evaluate_grid(*grids).reshape(m, n, 3)
            J = np.stack([solid.evaluate_grid(*grids, deriv=tuple(int(k == a) for k in range(3))).reshape(m, n, 3) for a in range(3)], axis=-1)
            det = np.linalg.det(J)
            orient = 1.0 if det.sum() >= 0 else -1.0
            # (r_a x r_b) . r_d is det J for d = u, w and -det J for d = v
            sign = (1.0 if end == 1 else -1.0) * (1.0 if d != 1 else -1.0) * orient
            normals = _unit_normals(solid, params, grids, others, sign, scale)
            tris = _nondegenerate(_grid_triangles(m, n, sign < 0), pts, tol)
            if len(tris):
                faces[(d, end)] = Sheet((d, end), (m, n), params, pts, normals, det, tris)
        lo, hi = faces.get((d, 0)), faces.get((d, 1))
        if lo is not None and hi is not None and np.all(np.abs(lo.points - hi.points) <= tol):
            if np.sum(lo.normals * hi.normals) < 0:  # the solid continues across the seam
                del faces[(d, 0)], faces[(d, 1)]
    return [faces[k] for k in sorted(faces)]


def knot_lines(spline, sheets=None, samples_per_line=48):
    """Iso-curves at the knots (the element edges) of a surface, or of the
    faces a solid shows: a list of ``(points (k, 3), params (k, ndir))``."""
    nd = spline._NDIR
    out = []
    if nd == 3:
        for sh in sheets if sheets is not None else solid_shell(spline):
            d, end = sh.side
            others = [a for a in range(3) if a != d]
            out += _iso_lines(spline, others, {d: spline.domain[d][end]}, samples_per_line)
        return out
    return _iso_lines(spline, [0, 1], {}, samples_per_line)


def _iso_lines(spline, axes, fixed, k):
    out = []
    for a in axes:
        other = [b for b in axes if b != a][0]
        kn = spline.knots[a]
        p = spline.degree[a]
        values = np.unique(kn[p: len(kn) - p])
        lo, hi = spline.domain[other]
        t = np.linspace(lo, hi, k if spline.degree[other] > 1 else 2)
        for val in values:
            params = np.empty((len(t), spline._NDIR))
            for ax, x in fixed.items():
                params[:, ax] = x
            params[:, a] = val
            params[:, other] = t
            out.append((_lift(spline.evaluate(params)), params))
    return out


# Point fields (Scene.add(field=...)): the still pictures and the viewer both
# colour by these.

def field_values(field, spline, params, points, det):
    """Values of an item's ``field`` at sample points: ``"det_J"`` or a
    callable of the points (N, 3) -> (N,)."""
    if isinstance(field, str):
        if field != "det_J":
            raise ValueError(f"field must be 'det_J', a callable of points or an array of point values, got {field!r}")
        if det is None:
            raise ValueError("field='det_J' needs a solid in 3-D")
        return det
    vals = np.asarray(field(points), dtype=float)
    if vals.shape != (len(points),):
        raise ValueError(f"field must return one value per point, got shape {vals.shape} for {len(points)} points")
    return vals


def field_name(field):
    """The label of a field's colour bar."""
    if isinstance(field, str):
        return "det J" if field == "det_J" else field
    name = getattr(field, "__name__", "field") if callable(field) else "field"
    return "field" if name.startswith("<") else name  # a lambda has no name to show


def mesh_field(field, m):
    """Values of ``field`` at a mesh's points: the name of its point data, a
    callable of the points, or an array of one value per point."""
    if isinstance(field, str):
        if field == "det_J" and "det_J" not in m.point_data:
            raise ValueError("field='det_J' needs a mesh with point data 'det_J' (a solid's mesh)")
        if field not in m.point_data:
            raise ValueError(f"field {field!r} is not in the mesh's point data {sorted(m.point_data)}")
        vals = np.asarray(m.point_data[field], dtype=float)
    elif callable(field):
        vals = np.asarray(field(_lift(m.points)), dtype=float)
    else:
        vals = np.asarray(field, dtype=float)
    if vals.shape != (len(m.points),):
        raise ValueError(f"field must give one value per mesh point ({len(m.points)}), got shape {vals.shape}")
    return vals


def field_range(values_list):
    """The colour range of a field: its finite values' least and greatest
    ((0, 1) when none is finite)."""
    allv = np.concatenate([np.ravel(v) for v in values_list]) if values_list else np.zeros(0)
    fin = allv[np.isfinite(allv)]
    return (float(fin.min()), float(fin.max())) if len(fin) else (0.0, 1.0)
