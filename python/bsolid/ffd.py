"""Free-form deformation (Sederberg & Parry 1986) with B-spline and NURBS lattices.

Points (the vertices of a triangle mesh, a point cloud) are embedded once in
a lattice solid ``r_ref(u, v, w)``: each point gets the parameters ``u`` with
``r_ref(u) = x``. Moving the lattice's control points (or changing its
weights) gives another solid ``r``; the deformed point is ``r(u)``, so the
deformation is the map ``phi = r o r_ref^-1``, smooth where the lattice is.

- :meth:`FFD.around` builds a box lattice of clamped uniform knots with its
  control points at the Greville abscissae: such a lattice is the affine map
  ``x = lo + (hi - lo) u`` (the linear precision of B-splines), so the
  parameters are ``(x - lo) / (hi - lo)``, exact and without iteration.
- ``FFD(solid, points)`` takes any solid as the undeformed lattice (a
  cylinder or torus lattice, a NURBS lattice) and embeds by Newton inversion
  (:meth:`~bsolid.splines.BSplineSolid.invert`), reporting the points it
  could not embed.

Every FFD is a value: :meth:`FFD.moved`, :meth:`FFD.with_control_points`
and :meth:`FFD.with_weights` return a new one that reuses the embedded
parameters.

>>> import numpy as np
>>> from bsolid import ffd
>>> pts = np.random.default_rng(1).uniform(-1, 1, (1000, 3))
>>> f = ffd.FFD.around(pts, shape=(4, 4, 4), degree=3, padding=0.1)
>>> f
FFD(lattice (4, 4, 4) of degree (3, 3, 3), 1000 points embedded by the affine box map)
>>> bool(np.abs(f.deform() - pts).max() < 1e-12 * 2.4)   # the undeformed lattice maps points to themselves
True
>>> g = f.moved(layer=("w", 3), by=(0.0, 0.0, 0.5))     # lift the top layer: a new FFD
>>> bool(np.all(g.deform()[:, 2] >= pts[:, 2]))
True
"""

from __future__ import annotations

import math
import os
import warnings

import numpy as np

from ._convert import as_float_array, as_int
from .splines import BSplineSolid

__all__ = ["FFD", "FoldWarning", "read_mesh", "write_mesh", "save", "load", "MESH_FORMATS"]

_NAMES = "uvw"


class FoldWarning(UserWarning):
    """The deformed lattice folds (``det J`` changes sign or vanishes inside a
    knot-span cell, or the whole lattice turns inside out): the deformed mesh
    may pass through itself there. A warning, not an error: the deformation
    is still computed."""


def _points(points, name="points"):
    p = as_float_array(points, name)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3), got shape {p.shape}")
    if len(p) == 0:
        raise ValueError(f"{name} must hold at least one point, got none (an empty mesh?)")
    # min and max pass over the points without a temporary; NaN and infinity show in them
    if not (math.isfinite(p.min()) and math.isfinite(p.max())):
        i = int(np.argwhere(~np.isfinite(p))[0][0])
        raise ValueError(f"{name} must be finite, got {p[i].tolist()} at [{i}]")
    return p


def _bounds(p, m=1024):
    """``(lo, hi)`` of points (N, 3) per coordinate. numpy's ``min(axis=0)``
    of a tall (N, 3) array is some 25 times slower than a reduction over
    contiguous rows: the points are reduced as rows of 3 m values first."""
    n = (len(p) // m) * m
    if n == 0:
        return p.min(axis=0), p.max(axis=0)
    rows = p[:n].reshape(-1, 3 * m)
    lo, hi = rows.min(axis=0).reshape(m, 3).min(axis=0), rows.max(axis=0).reshape(m, 3).max(axis=0)
    if n < len(p):
        lo, hi = np.minimum(lo, p[n:].min(axis=0)), np.maximum(hi, p[n:].max(axis=0))
    return lo, hi


def _per_dir(value, name):
    """One int for the three directions, or three."""
    if isinstance(value, (list, tuple, np.ndarray)):
        items = list(value)
        if len(items) != 3:
            raise ValueError(f"{name} must be one integer or three (u, v, w), got {len(items)} values")
        return tuple(as_int(v, f"{name}[{d}] ({_NAMES[d]}-direction)") for d, v in enumerate(items))
    v = as_int(value, name)
    return (v, v, v)


def _clamped_uniform(n, p):
    """The clamped uniform knot vector of n control points of degree p on [0, 1]."""
    return np.concatenate([np.zeros(p + 1), np.arange(1, n - p) / (n - p), np.ones(p + 1)])


def _greville(knots, p, n):
    """The Greville abscissae (mean of p consecutive knots): with control
    points there, a B-spline is the identity ``sum g_i N_i(u) = u``."""
    c = np.concatenate([[0.0], np.cumsum(knots)])
    return (c[p + 1:p + 1 + n] - c[1:1 + n]) / p


def _caller_level():
    """The ``stacklevel`` of the first frame outside this module: a warning
    points at the user's call, whichever method raised it."""
    import sys

    frame, level = sys._getframe(1), 1
    while frame is not None and frame.f_code.co_filename == __file__:
        frame, level = frame.f_back, level + 1
    return level


def _readonly(a):
    a.setflags(write=False)
    return a


def _like(ref, control_points, weights):
    """A solid of ``ref``'s degrees, knots and closedness with other control points and weights."""
    return BSplineSolid(control_points, degree=ref.degree, knots=[list(k) for k in ref.knots], weights=weights, closed=ref.closed)


class FFD:
    """A free-form deformation: a lattice solid and the parameters of the
    points embedded in it.

    Parameters
    ----------
    solid : BSplineSolid
        The undeformed lattice, in 3-D and valid (not folded); any solid:
        a box, a cylinder, a torus, a NURBS.
    points : array (N, 3), optional
        The points to embed, by inversion of ``solid``. Without them, each
        :meth:`deform` call embeds the points it is given.
    outside : "keep" or "raise"
        A point that cannot be embedded (outside the lattice: the inversion
        does not reach it within ``tol``) stays where it is (``"keep"``), or
        is a ValueError (``"raise"``).
    tol : float, optional
        The inversion's tolerance (default 1e-12 times the size of the net).

    Raises
    ------
    TypeError
        ``solid`` is not a BSplineSolid.
    ValueError
        A solid not in 3-D or folded, points not of shape (N, 3), empty or
        not finite, a point outside with ``outside="raise"``.

    Notes
    -----
    The deformation of a point with parameters ``u`` is ``r(u)``, ``r`` the
    deformed lattice; its Jacobian is ``J(u) J_ref(u)^-1``, so normals map by
    the inverse transpose of that (:meth:`deform_normals`) and volumes by its
    determinant (:meth:`jacobian_determinant`). Points on the faces, edges and
    corners of the lattice have parameters on the domain's boundary, which
    the clamped basis evaluates like any other (unlike PyGeM's issue 272,
    where points on the box faces did not move).
    """

    __slots__ = ("_ref", "_lattice", "_box", "_points", "_params", "_inside", "_outside", "_tol", "_fold_checked")

    def __init__(self, solid, points=None, *, outside="keep", tol=None):
        if not isinstance(solid, BSplineSolid):
            raise TypeError(f"solid must be a BSplineSolid (the lattice), got {type(solid).__name__}")
        if solid.dim != 3:
            raise ValueError(f"the lattice must be a solid in 3-D, got control points of {solid.dim} coordinates")
        rep = solid.validity_report()
        if not rep.valid:
            raise ValueError(f"the lattice is folded (det J changes sign in {len(rep.folded)} of {rep.cells} knot-span cells): "
                             "points cannot be embedded in it one to one")
        self._init(solid, solid, None, outside, tol)
        if points is not None:
            self._embed_into_self(points)

    def _init(self, ref, lattice, box, outside, tol):
        if outside not in ("keep", "raise"):
            raise ValueError(f"outside must be 'keep' or 'raise', got {outside!r}")
        if tol is not None:
            t = float(as_float_array(tol, "tol"))
            if not (t > 0 and math.isfinite(t)):
                raise ValueError(f"tol must be a positive finite number, got {tol!r}")
            tol = t
        put = object.__setattr__
        put(self, "_ref", ref)
        put(self, "_lattice", lattice)
        put(self, "_box", box)
        put(self, "_outside", outside)
        put(self, "_tol", tol)
        put(self, "_points", None)
        put(self, "_params", None)
        put(self, "_inside", None)
        put(self, "_fold_checked", lattice is ref)

    def _embed_into_self(self, points, checked=False):
        pts = points if checked else _points(points)
        params, inside = self._embed(pts)
        object.__setattr__(self, "_points", _readonly(np.array(pts)))
        object.__setattr__(self, "_params", _readonly(params))
        object.__setattr__(self, "_inside", _readonly(inside))

    @classmethod
    def around(cls, points, shape=(4, 4, 4), degree=3, padding=0.05, *, outside="keep") -> "FFD":
        """A box lattice around ``points``, the points embedded in it.

        The box is the points' bounding box grown by ``padding`` times its
        longest side on every side (so a flat set of points still gets a box
        of some thickness). Its knots are clamped uniform on [0, 1] and its
        control points sit at the Greville abscissae, so the lattice is the
        affine map ``x = lo + (hi - lo) u`` and the embedding is
        ``u = (x - lo) / (hi - lo)``: exact, with no iteration (``r(u)``
        gives the points back to rounding).

        Parameters
        ----------
        points : array (N, 3)
            Finite points, at least one, not all the same.
        shape : int or (int, int, int)
            Control points per direction, each at least ``degree + 1``.
        degree : int or (int, int, int)
            At least 1. ``shape = degree + 1`` is a Bézier volume, the
            lattice of Sederberg and Parry.
        padding : float
            At least 0, a fraction of the bounding box's longest side.
        outside : "keep" or "raise"
            What :meth:`deform` does later with points given to it that lie
            outside the box.

        Raises
        ------
        ValueError
            Bad points (empty, not finite, all coincident), a shape below
            ``degree + 1``, a negative padding, or a flat set of points with
            ``padding=0``.

        Examples
        --------
        >>> import numpy as np
        >>> from bsolid import ffd
        >>> f = ffd.FFD.around([[0, 0, 0], [2, 1, 0]], shape=(5, 4, 2), degree=(3, 2, 1), padding=0.25)
        >>> f.lattice.domain, f.box
        (((0.0, 1.0), (0.0, 1.0), (0.0, 1.0)), (array([-0.5, -0.5, -0.5]), array([2.5, 1.5, 0.5])))
        >>> f.params
        array([[0.16666667, 0.25      , 0.5       ],
               [0.83333333, 0.75      , 0.5       ]])
        """
        pts = _points(points)
        deg = _per_dir(degree, "degree")
        shp = _per_dir(shape, "shape")
        from ._limits import MAX_DEGREE, limits

        for d in range(3):
            if not 1 <= deg[d] <= MAX_DEGREE:
                raise ValueError(f"degree must be from 1 to {MAX_DEGREE} in every direction, got {deg[d]} in the {_NAMES[d]}-direction")
            if shp[d] < deg[d] + 1:
                raise ValueError(f"shape must be at least degree + 1 in every direction: the {_NAMES[d]}-direction has "
                                 f"{shp[d]} control points and degree {deg[d]}, so it needs at least {deg[d] + 1}")
        need = math.prod(shp) * 3 * 8
        if need > limits()["max_bytes"]:
            raise ValueError(f"shape: a lattice of {' x '.join(map(str, shp))} control points would need {need} bytes, above the limit of "
                             f"{limits()['max_bytes']} bytes (bsolid.set_limits(max_bytes=...) or BSOLID_MAX_BYTES raises it)")
        pad = float(as_float_array(padding, "padding"))
        if not (pad >= 0 and math.isfinite(pad)):
            raise ValueError(f"padding must be a finite number of at least 0, got {padding!r}")
        lo, hi = _bounds(pts)
        ext = hi - lo
        size = float(ext.max())
        if not size > 0:
            raise ValueError(f"points must not all coincide, got {len(pts)} point(s) at {lo.tolist()}: no box around them")
        if pad == 0 and not np.all(ext > 0):
            d = int(np.argmin(ext))
            raise ValueError(f"points are flat in {'xyz'[d]} (zero extent) and padding is 0: give padding > 0 for a box of some thickness")
        lo, hi = lo - pad * size, hi + pad * size
        knots = [_clamped_uniform(shp[d], deg[d]) for d in range(3)]  # before the Greville abscissae: as the solid stores them
        g = [lo[d] + (hi[d] - lo[d]) * _greville(knots[d], deg[d], shp[d]) for d in range(3)]
        # the ends exactly: Greville abscissae 0 and 1 of a clamped vector
        for d in range(3):
            g[d][0], g[d][-1] = lo[d], hi[d]
        cp = np.stack(np.meshgrid(*g, indexing="ij"), axis=-1)
        ref = BSplineSolid(cp, degree=deg, knots=knots)
        self = object.__new__(cls)
        self._init(ref, ref, (_readonly(lo), _readonly(hi)), outside, None)
        self._embed_into_self(pts, checked=True)
        return self

    # ----- immutability -----------------------------------------------------
    def __setattr__(self, name, value):
        raise AttributeError("FFD is immutable; moved(), with_control_points() and with_weights() return new ones")

    __delattr__ = __setattr__

    def __repr__(self):
        n = "no points" if self._points is None else f"{len(self._points)} points"
        how = "by the affine box map" if self._box is not None else "by inversion"
        moved = "" if self._lattice is self._ref else ", deformed"
        out = "" if self._inside is None or self._inside.all() else f", {int((~self._inside).sum())} outside"
        return f"FFD(lattice {self._ref.shape} of degree {self._ref.degree}, {n} embedded {how}{out}{moved})"

    # ----- properties -------------------------------------------------------
    @property
    def lattice(self) -> BSplineSolid:
        """The deformed lattice (the undeformed one until a control point moves)."""
        return self._lattice

    @property
    def reference(self) -> BSplineSolid:
        """The undeformed lattice the points are embedded in."""
        return self._ref

    @property
    def box(self):
        """``(lo, hi)`` of a box lattice made by :meth:`around` (its affine
        map), or None for a lattice embedded by inversion."""
        return self._box

    @property
    def points(self):
        """The embedded points (N, 3), read-only, or None."""
        return self._points

    @property
    def params(self):
        """Their parameters (N, 3), read-only, or None. A point outside has
        those of the closest point found (``inside`` is False)."""
        return self._params

    @property
    def inside(self):
        """Which embedded points lie in the lattice (N,) bool, read-only, or None;
        the others stay where they are."""
        return self._inside

    @property
    def control_points(self) -> np.ndarray:
        """The deformed lattice's control points (read-only)."""
        return self._lattice.control_points

    @property
    def weights(self):
        """The deformed lattice's weights, or None."""
        return self._lattice.weights

    @property
    def shape(self) -> tuple:
        """Control points per direction."""
        return self._ref.shape

    # ----- embedding ----------------------------------------------------------
    def _embed(self, pts):
        """``(params, inside)`` of points (N, 3), by the box's affine map or by inversion."""
        if self._box is not None:
            lo, hi = self._box
            # a division, not a product with the reciprocal: x in [lo, hi] gives u in [0, 1] exactly
            params = np.subtract(pts, lo)
            params /= hi - lo
            if params.min() >= 0 and params.max() <= 1:  # all inside: no per-point test
                inside = np.ones(len(pts), dtype=bool)
            else:
                inside = np.all((params >= 0) & (params <= 1), axis=1)
                np.clip(params, 0.0, 1.0, out=params)
        else:
            found = self._ref.invert(pts, self._tol)
            params, inside = np.array(found.params), np.array(found.converged)
        if self._outside == "raise" and not inside.all():
            out = np.flatnonzero(~inside)
            i = int(out[0])
            raise ValueError(f"points: {len(out)} of {len(pts)} lie outside the lattice (could not be embedded), the first "
                             f"{pts[i].tolist()} at [{i}]; outside='keep' leaves them where they are")
        return params, inside

    def _embedded(self, points, name="points"):
        """``(points, params, inside)``: the embedded ones (``points`` None or
        the same values) or ``points`` embedded now."""
        if points is None:
            if self._points is None:
                raise ValueError(f"{name}: this FFD has no embedded points; give them here or to FFD(solid, points)")
            return self._points, self._params, self._inside
        if points is self._points:
            return self._points, self._params, self._inside
        pts = _points(points, name)
        if self._points is not None and pts.shape == self._points.shape and np.array_equal(pts, self._points):
            return self._points, self._params, self._inside
        params, inside = self._embed(pts)
        return pts, params, inside

    def embed(self, points) -> "FFD":
        """The same lattice (deformed as it is) with other points embedded."""
        new = self._copy(self._lattice)
        new._embed_into_self(points)
        return new

    # ----- new lattices ---------------------------------------------------------
    def _copy(self, lattice):
        new = object.__new__(FFD)
        for name in FFD.__slots__:
            object.__setattr__(new, name, getattr(self, name))
        object.__setattr__(new, "_lattice", lattice)
        object.__setattr__(new, "_fold_checked", lattice is self._ref)
        return new

    def with_control_points(self, control_points) -> "FFD":
        """A new FFD whose lattice has these control points (shape of
        :attr:`control_points`), the weights kept; the embedded parameters
        are reused."""
        cp = as_float_array(control_points, "control_points")
        want = self._ref.control_points.shape
        if cp.shape != want:
            raise ValueError(f"control_points must have the lattice's shape {want}, got shape {cp.shape}")
        return self._copy(_like(self._ref, cp, self._lattice.weights))

    def with_weights(self, weights) -> "FFD":
        """A new FFD whose lattice has these weights (shape :attr:`shape`,
        positive; None for a polynomial lattice): a NURBS lattice pulls the
        points toward the control points of larger weight."""
        if weights is not None:
            w = as_float_array(weights, "weights")
            if w.shape != self.shape:
                raise ValueError(f"weights must have the lattice's shape {self.shape}, got shape {w.shape}")
            weights = w
        return self._copy(_like(self._ref, self._lattice.control_points, weights))

    def moved(self, index=None, *, mask=None, layer=None, by) -> "FFD":
        """A new FFD with some control points moved by ``by``.

        Exactly one of:

        - ``index=(i, j, k)``, or an integer array (K, 3) of them (negative
          indices count from the end, as in numpy);
        - ``mask``: a boolean array of the lattice's :attr:`shape`;
        - ``layer=("w", 3)``: every control point with index 3 along w
          (a direction "u", "v", "w" and an index).

        ``by`` is one displacement (3,) for every chosen point, or one per
        point: (K, 3) for K indices or K points of the mask, or the shape of
        the layer ``(n_a, n_b, 3)``, or for a mask the lattice's full
        ``shape + (3,)`` (read where the mask is set).

        Examples
        --------
        >>> from bsolid import ffd
        >>> f = ffd.FFD.around([[0, 0, 0], [1, 1, 1]], shape=4, degree=2, padding=0)
        >>> f.moved(index=(3, 3, 3), by=(0.5, 0, 0)).deform()[1].tolist()   # the corner follows its control point
        [1.5, 1.0, 1.0]
        """
        given = [k for k, v in (("index", index), ("mask", mask), ("layer", layer)) if v is not None]
        if len(given) != 1:
            raise TypeError(f"moved() takes exactly one of index=, mask=, layer=, got {', '.join(g + '=' for g in given) or 'none'}")
        shape = self.shape
        cp = np.array(self._lattice.control_points)
        d = as_float_array(by, "by")
        if not np.isfinite(d).all():
            raise ValueError(f"by must be finite, got {by!r}")
        if index is not None:
            idx = np.asarray(index)
            if idx.dtype.kind not in "iu" or idx.shape[-1:] != (3,) or idx.ndim > 2:
                raise ValueError(f"index must be 3 integers (i, j, k) or an integer array (K, 3), got {index!r}")
            idx = idx.reshape(-1, 3)
            for c in range(3):
                bad = (idx[:, c] < -shape[c]) | (idx[:, c] >= shape[c])
                if bad.any():
                    raise ValueError(f"index {tuple(int(x) for x in idx[np.argmax(bad)])} is outside the lattice of shape {shape}")
            idx = idx % np.array(shape)
            dd = self._displacements(d, len(idx), "index")
            np.add.at(cp, (idx[:, 0], idx[:, 1], idx[:, 2]), dd)
        elif mask is not None:
            m = np.asarray(mask)
            if m.dtype != bool or m.shape != shape:
                raise ValueError(f"mask must be a boolean array of the lattice's shape {shape}, got {m.dtype} of shape {m.shape}")
            if d.shape == shape + (3,):
                cp[m] += d[m]
            else:
                cp[m] += self._displacements(d, int(m.sum()), "mask")
        else:
            if not (isinstance(layer, (tuple, list)) and len(layer) == 2):
                raise ValueError(f"layer must be a pair (direction, index) such as ('w', 3), got {layer!r}")
            name, k = layer
            if name in (0, 1, 2):
                axis = int(name)
            elif isinstance(name, str) and len(name) == 1 and name in _NAMES:
                axis = _NAMES.index(name)
            else:
                raise ValueError(f"layer's direction must be 'u', 'v' or 'w' (or 0, 1, 2), got {name!r}")
            k = as_int(k, "layer's index")
            n = shape[axis]
            if not -n <= k < n:
                raise ValueError(f"layer ({_NAMES[axis]!r}, {k}) is outside the lattice: the {_NAMES[axis]}-direction has {n} control points")
            sl = [slice(None)] * 3
            sl[axis] = k % n
            view = cp[tuple(sl)]
            if d.shape not in ((3,), view.shape):
                raise ValueError(f"by must have shape (3,) or the layer's shape {view.shape}, got shape {d.shape}")
            view += d
        return self._copy(_like(self._ref, cp, self._lattice.weights))

    @staticmethod
    def _displacements(d, k, what):
        if d.shape == (3,) or d.shape == (k, 3):
            return np.broadcast_to(d, (k, 3))
        raise ValueError(f"by must have shape (3,) or ({k}, 3) for the {k} control points of {what}, got shape {d.shape}")

    # ----- the deformation -------------------------------------------------------
    def validity_report(self):
        """The deformed lattice's :meth:`~bsolid.splines.BSplineSolid.validity_report`."""
        return self._lattice.validity_report()

    def folds(self) -> bool:
        """Whether the deformed lattice folds: a knot-span cell whose ``det J``
        changes sign or vanishes inside, or an orientation opposite to the
        undeformed lattice's (the whole mesh turned inside out)."""
        if self._lattice is self._ref:
            return False
        rep = self._lattice.validity_report()
        return (not rep.valid) or rep.orientation != self._ref.validity_report().orientation

    def _warn_fold(self):
        if self._fold_checked:
            return
        object.__setattr__(self, "_fold_checked", True)
        if self.folds():
            rep = self._lattice.validity_report()
            where = f"det J changes sign in {len(rep.folded)} of {rep.cells} knot-span cells" if rep.folded else "the lattice is turned inside out"
            warnings.warn(f"the deformed lattice folds ({where}, det J in [{rep.min_det:.4g}, {rep.max_det:.4g}]): "
                          "the deformed points may pass through each other there", FoldWarning, stacklevel=_caller_level())

    def deform(self, points=None) -> np.ndarray:
        """The deformed points (N, 3): the deformed lattice at the embedded
        parameters.

        ``points`` None (or the embedded points again) reuses the embedding;
        other points are embedded first (by the box's affine map or by
        inversion). Points outside the lattice stay where they are.

        Warns
        -----
        FoldWarning
            The deformed lattice folds (once per FFD).
        """
        pts, params, inside = self._embedded(points)
        self._warn_fold()
        if inside.all():
            return self._lattice.evaluate(params)
        out = np.array(pts)
        if inside.any():
            out[inside] = self._lattice.evaluate(params[inside])
        return out

    def _jacobians(self, points):
        """``(points, inside, J, J_ref)``: the points, which are in the
        lattice, and at those the Jacobians (K, 3, 3) of the deformed and the
        undeformed lattice; the deformation's is ``M = J J_ref^-1``."""
        pts, params, inside = self._embedded(points)
        self._warn_fold()
        u = params[inside]
        J = self._lattice.jacobian(u)
        if self._box is not None:
            lo, hi = self._box
            return pts, inside, J, np.broadcast_to(np.diag(hi - lo), J.shape)
        return pts, inside, J, self._ref.jacobian(u)

    def jacobian_determinant(self, points=None) -> np.ndarray:
        """``det M`` at the embedded points (N,), ``M = J(u) J_ref(u)^-1`` the
        deformation's Jacobian: the local ratio of volumes,
        ``det J(u) / det J_ref(u)``; 1 for the undeformed lattice and for
        points outside; <= 0 where it folds (inf or NaN where the undeformed
        lattice itself degenerates, on a collapsed axis or pole)."""
        _, inside, J, Jr = self._jacobians(points)
        out = np.ones(len(inside))
        with np.errstate(divide="ignore", invalid="ignore"):
            out[inside] = np.linalg.det(J) / np.linalg.det(Jr)
        return out

    def deform_normals(self, normals, points=None) -> np.ndarray:
        """Normals at the embedded points (N, 3), mapped by the inverse
        transpose of the deformation's Jacobian ``M = J(u) J_ref(u)^-1`` and
        normalised: exact, not recomputed from faces.

        ``M^-T n = J^-T (J_ref^T n)``, and ``J^-T v`` is computed as the
        adjugate ``v_0 (b x c) + v_1 (c x a) + v_2 (a x b)`` (``a, b, c`` the
        columns of ``J``) times the sign of ``det J``: no matrix is inverted,
        so a degenerate point (det J = 0) still gets a direction. Normals of
        points outside the lattice are only normalised; zero normals stay zero."""
        n = as_float_array(normals, "normals")
        pts, inside, J, Jr = self._jacobians(points)
        if n.shape != pts.shape:
            raise ValueError(f"normals must have the points' shape {pts.shape}, got shape {n.shape}")
        if not np.isfinite(n).all():
            raise ValueError("normals must be finite")
        out = np.array(n)
        v = np.einsum("aji,aj->ai", Jr, n[inside])  # J_ref^T n
        a, b, c = J[:, :, 0], J[:, :, 1], J[:, :, 2]
        m = v[:, :1] * np.cross(b, c) + v[:, 1:2] * np.cross(c, a) + v[:, 2:] * np.cross(a, b)
        # the adjugate is det J times J^-T: its sign undone (J_ref^T n has none to undo)
        m *= np.where(np.einsum("ij,ij->i", a, np.cross(b, c)) < 0, -1.0, 1.0)[:, None]
        out[inside] = m
        length = np.linalg.norm(out, axis=1)
        ok = length > 0
        out[ok] /= length[ok, None]
        return out


# ----- meshes in and out ----------------------------------------------------------------------

#: The mesh formats :func:`read_mesh` and :func:`write_mesh` handle, and the
#: library that does each (both in the extra ``bsolid[io]``).
MESH_FORMATS = {".stl": "meshio", ".obj": "meshio", ".ply": "meshio", ".off": "meshio", ".vtu": "meshio", ".vtk": "meshio",
                ".glb": "trimesh", ".gltf": "trimesh"}


def _ext(path):
    ext = os.path.splitext(str(path))[1].lower()
    if ext not in MESH_FORMATS:
        raise ValueError(f"path must end in {', '.join(MESH_FORMATS)}, got {str(path)!r}")
    return ext


def read_mesh(path):
    """The triangles of a mesh file as a :class:`~bsolid.mesh.TriangleMesh`,
    the vertices in the file's order (nothing merged or dropped).

    STL, OBJ, PLY, OFF, VTU, VTK through meshio; GLB and glTF through
    trimesh (``process=False``; the scene's meshes concatenated). Quads
    (and other polygons of meshio's cell blocks) are split into triangles
    from their first vertex. An STL stores no vertex list, only the corners
    of each triangle: its equal corners are merged into one vertex (meshio)
    and the vertices numbered in the order the triangles first use them, so
    the triangles keep their order and the surface its topology.

    Raises
    ------
    FileFormatError
        The file does not load, or holds no triangles; its message starts
        with the path.
    """
    from ._extras import require
    from .io import FileFormatError
    from .mesh import TriangleMesh

    ext = _ext(path)
    if not os.path.isfile(str(path)):
        raise FileFormatError(f"{path}: no such file" if not os.path.exists(str(path)) else f"{path}: not a regular file")
    try:
        if MESH_FORMATS[ext] == "trimesh":
            trimesh = require("trimesh", "io", f"reading {ext}")
            loaded = trimesh.load(str(path), process=False, force="mesh")
            V, F = np.asarray(loaded.vertices, dtype=np.float64), np.asarray(loaded.faces, dtype=np.int64)
        else:
            meshio = require("meshio", "io", f"reading {ext}")
            import logging

            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                logging.getLogger("meshio").setLevel(logging.ERROR)
                m = meshio.read(str(path))
            V = np.asarray(m.points, dtype=np.float64)
            parts = []
            for block in m.cells:
                c = np.asarray(block.data, dtype=np.int64)
                if block.type == "triangle":
                    parts.append(c)
                elif block.type in ("quad", "polygon") or (c.ndim == 2 and c.shape[1] > 3 and block.type.startswith("polygon")):
                    parts += [c[:, [0, k, k + 1]] for k in range(1, c.shape[1] - 1)]
            F = np.concatenate(parts) if parts else np.zeros((0, 3), dtype=np.int64)
            if ext == ".stl" and len(F):
                # meshio merges an STL's corners into sorted unique points: number
                # them in the order the triangles first use them instead
                flat = F.ravel()
                _, first = np.unique(flat, return_index=True)
                order = flat[np.sort(first)]
                renumber = np.full(len(V), -1, dtype=np.int64)
                renumber[order] = np.arange(len(order))
                V, F = V[order], renumber[F]
    except ModuleNotFoundError:
        raise
    except Exception as exc:  # noqa: BLE001 - every reader's failure is a bad file
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise FileFormatError(f"{path}: not a readable {ext[1:].upper()} mesh: {msg}") from None
    if V.size == 0:
        raise FileFormatError(f"{path}: the mesh is empty (no points)")
    if V.ndim != 2 or V.shape[1] not in (2, 3):
        raise FileFormatError(f"{path}: points must have 2 or 3 coordinates, got shape {V.shape}")
    if V.shape[1] == 2:
        V = np.column_stack([V, np.zeros(len(V))])
    if len(F) == 0:
        raise FileFormatError(f"{path}: the file holds no triangles ({len(V)} points)")
    try:
        return TriangleMesh(V, F)
    except ValueError as exc:
        raise FileFormatError(f"{path}: {exc}") from None


def write_mesh(path, mesh) -> None:
    """Write a triangle mesh (a :class:`~bsolid.mesh.TriangleMesh`, a
    ``trimesh.Trimesh`` or a ``(points, triangles)`` pair) by the extension,
    atomically, the vertices and triangles in their order: STL, OBJ, PLY,
    OFF, VTU, VTK through meshio, GLB and glTF through trimesh. STL and glTF
    store float32 coordinates."""
    from ._extras import require
    from ._files import atomic_target, atomic_write
    from .mesh import TriangleMesh

    ext = _ext(path)
    if isinstance(mesh, tuple) and len(mesh) == 2:
        mesh = TriangleMesh(*mesh)
    elif not isinstance(mesh, TriangleMesh) and hasattr(mesh, "vertices") and hasattr(mesh, "faces"):
        mesh = TriangleMesh(np.asarray(mesh.vertices), np.asarray(mesh.faces))
    if not isinstance(mesh, TriangleMesh):
        raise TypeError(f"mesh must be a TriangleMesh, a trimesh.Trimesh or a (points, triangles) pair, got {type(mesh).__name__}")
    if len(mesh.cells) == 0:
        raise ValueError(f"nothing to write to {str(path)!r}: the mesh has no triangles")
    V, F = np.array(mesh.points), np.array(mesh.cells)
    if MESH_FORMATS[ext] == "trimesh":
        trimesh = require("trimesh", "io", f"writing {ext}")
        tm = trimesh.Trimesh(vertices=V, faces=F, process=False)
        if ext == ".glb":
            data = tm.export(file_type="glb")
        else:
            files = tm.export(file_type="gltf", embed_buffers=True)
            data = files["model.gltf"] if isinstance(files, dict) else files
        atomic_write(path, data if isinstance(data, bytes) else data.encode())
        return
    meshio = require("meshio", "io", f"writing {ext}")
    kw = {"binary": True} if ext in (".stl", ".ply") else {}
    fmt = {".stl": "stl", ".obj": "obj", ".ply": "ply", ".off": "off", ".vtu": "vtu", ".vtk": "vtk"}[ext]
    with atomic_target(path) as tmp:
        meshio.Mesh(V, [("triangle", F.astype(np.int32))]).write(tmp, file_format=fmt, **kw)


# ----- lattice files ----------------------------------------------------------------------------------


def save(path, ffd) -> None:
    """Write an FFD's lattice as a bsolid JSON file (``bsolid lattice``).

    The first spline, named ``"lattice"``, is the deformed lattice (the one
    to edit); a box lattice stores its box in the file's metadata
    (``{"ffd": {"box": [lo, hi]}}``), from which the undeformed lattice is
    rebuilt; any other lattice stores the undeformed one as a second spline
    ``"reference"``. The embedded points are not stored."""
    from .io import Entry, save as save_model

    if not isinstance(ffd, FFD):
        raise TypeError(f"ffd must be an FFD, got {type(ffd).__name__}")
    entries = [Entry("lattice", ffd.lattice)]
    meta = {"ffd": {"version": 1}}
    if ffd.box is not None:
        meta["ffd"]["box"] = [ffd.box[0].tolist(), ffd.box[1].tolist()]
    else:
        entries.append(Entry("reference", ffd.reference))
    save_model(path, entries, metadata=meta)


def load(path, points=None, *, outside="keep") -> FFD:
    """An FFD from a lattice file written by :func:`save` (or any bsolid JSON
    file of one solid, taken as the undeformed lattice), with ``points``
    embedded when given.

    Raises
    ------
    FileFormatError
        Not a lattice file: a bad file, no solid named ``lattice``, a box
        that does not match the lattice's knots, or a lattice that is not a
        solid in 3-D.
    """
    from .io import FileFormatError, load_model

    model = load_model(path)
    names = {e.name: e.spline for e in model}
    meta = dict(model.metadata or {}).get("ffd")
    lattice = names.get("lattice", model[0].spline if len(model) == 1 else None)
    if lattice is None:
        raise FileFormatError(f"{path}: no spline named 'lattice' among {len(model)} (not a lattice file of bsolid lattice)")
    if not isinstance(lattice, BSplineSolid) or lattice.dim != 3:
        raise FileFormatError(f"{path}: the lattice must be a solid in 3-D, got {lattice!r}")
    box = meta.get("box") if isinstance(meta, dict) else None
    try:
        if box is not None:
            lo, hi = (np.asarray(b, dtype=float) for b in box)
            if lo.shape != (3,) or hi.shape != (3,) or not np.all(hi > lo):
                raise ValueError(f"the box must be two corners lo < hi of 3 numbers, got {box!r}")
            base = FFD.around(np.array([lo, hi]), shape=lattice.shape, degree=lattice.degree, padding=0.0, outside=outside)
            ref = base.reference
            if lattice.closed != (False, False, False) or any(not np.array_equal(a, b) for a, b in zip(lattice.knots, ref.knots)):
                raise ValueError("the lattice's knots are not those of its box (clamped uniform)")
            f = base._copy(lattice)
            object.__setattr__(f, "_points", None)
            object.__setattr__(f, "_params", None)
            object.__setattr__(f, "_inside", None)
        else:
            ref = names.get("reference", lattice)
            f = FFD(ref, outside=outside)
            if lattice is not ref:
                if lattice.shape != ref.shape or lattice.degree != ref.degree or any(not np.array_equal(a, b) for a, b in zip(lattice.knots, ref.knots)):
                    raise ValueError("the lattice and its reference differ in shape, degree or knots")
                f = f._copy(lattice)
    except (ValueError, TypeError) as exc:
        raise FileFormatError(f"{path}: {exc}") from None
    return f if points is None else f.embed(points)
