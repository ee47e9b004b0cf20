"""B-spline and NURBS curves, surfaces and solids.

The three classes are thin faces over one tensor-product type of the Rust
core, with 1, 2 or 3 parametric directions:

.. math::

    \\mathbf r(u, v, w) = \\frac{\\sum_{ijk} h_{ijk}\\,\\mathbf p_{ijk}\\,N_{i,p}(u)\\,N_{j,q}(v)\\,N_{k,r}(w)}
                            {\\sum_{ijk} h_{ijk}\\,N_{i,p}(u)\\,N_{j,q}(v)\\,N_{k,r}(w)}

with degrees ``(p, q, r)``, knot vectors ``U, V, W`` and weights ``h`` (all 1
for a polynomial B-spline). See ``docs/notation.md`` for the paper's and
Mathematica's names of the same things.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _core
from ._convert import as_bool, as_float_array, as_int, knots_per_direction, per_direction

__all__ = ["BSplineCurve", "BSplineSurface", "BSplineSolid", "basis", "BasisFunctions", "Inversion", "Quadrature"]

_NAMES = "uvw"


class Inversion(NamedTuple):
    """What :meth:`BSplineSolid.invert` returns, one entry per point."""

    #: The parameters found, shape (..., 3); for a point outside the solid,
    #: those of the closest point the iteration reached.
    params: np.ndarray
    #: ``distance <= tol``, shape (...,).
    converged: np.ndarray
    #: ``|r(params) - point|``, shape (...,).
    distance: np.ndarray


class Quadrature(NamedTuple):
    """What :meth:`BSplineSolid.quadrature` returns: a rule with
    ``sum f(points) * weights`` the integral of ``f`` over the solid."""

    #: Parameters of the nodes, shape (N, 3).
    params: np.ndarray
    #: The nodes in space, shape (N, 3).
    points: np.ndarray
    #: ``w_gauss |det J|`` per node, shape (N,).
    weights: np.ndarray


class BasisFunctions(NamedTuple):
    """What ``basis_functions`` of a curve, a surface or a solid returns: the non-zero basis functions at each point."""

    #: Flat indices of the control points, int64, shape (..., nb).
    indices: np.ndarray
    #: The functions' values, (..., nb), or with derivatives (..., k, nb).
    values: np.ndarray


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _degree_entry(v, label):
    return None if v is None else as_int(v, label)


class _TensorProduct:
    """Common face of the curve, surface and solid classes."""

    _NDIR = 0
    __slots__ = ("_s",)

    def __init__(self, control_points, *, degree=None, knots=None, weights=None, closed=False):
        nd = self._NDIR
        cp = as_float_array(control_points, "control_points")
        w = None if weights is None else as_float_array(weights, "weights")
        degrees = per_direction(degree, nd, "degree", scalar=_degree_entry)
        closed_ = per_direction(closed, nd, "closed", scalar=as_bool)
        knots_ = knots_per_direction(knots, nd)
        object.__setattr__(self, "_s", _core.TensorSpline(nd, cp, w, degrees, knots_, closed_))

    # ----- immutability -------------------------------------------------
    def __setattr__(self, name, value):
        raise AttributeError(f"{type(self).__name__} is immutable; operations return new objects")

    def __delattr__(self, name):
        raise AttributeError(f"{type(self).__name__} is immutable")

    def __reduce__(self):
        state = self._net_state()
        if state is not None:
            # the result of an operation evaluates from its homogeneous net:
            # the copy takes that net, so it evaluates bit for bit the same
            return (_rebuild_from_net, (type(self), state))
        return (_rebuild, (type(self), self.control_points, self.degree, self.knots, self.weights, self.closed))

    def _net_state(self):
        """The homogeneous net this spline evaluates from, when that net is
        primary (the result of refinement or another operation), as a dict of
        plain values: what a copy needs to evaluate bit for bit the same.
        None for a spline built from control points (they rebuild the net)."""
        h = self._s.homogeneous
        if h is None:
            return None
        net, scale = h
        s = self._s
        return {
            "dim": s.dim, "degree": list(s.degree), "knots": [list(k) for k in s.knots],
            "n": list(s.control_points.shape[:-1]), "closed": list(s.closed), "rational": s.rational,
            "net": np.asarray(net), "weight_scale": float(scale),
        }

    def __eq__(self, other):
        if type(other) is not type(self):
            return NotImplemented
        a, b = self._s, other._s
        return (
            a.degree == b.degree
            and a.closed == b.closed
            and a.knots == b.knots
            and np.array_equal(a.control_points, b.control_points)
            and ((a.weights is None and b.weights is None) or (a.weights is not None and b.weights is not None and np.array_equal(a.weights, b.weights)))
        )

    __hash__ = None

    # ----- properties ---------------------------------------------------
    def _per_dir(self, values):
        return values[0] if self._NDIR == 1 else tuple(values)

    @property
    def degree(self):
        """Degree per direction (an int for a curve, a tuple otherwise)."""
        return self._per_dir(self._s.degree)

    @property
    def knots(self):
        """Knot vector per direction as read-only float64 arrays (one array for a curve).

        A closed direction with ``n`` control points stores the ``n + 2 degree + 1``
        knots of its wrapped net.
        """
        return self._per_dir([_readonly(np.array(k)) for k in self._s.knots])

    @property
    def control_points(self) -> np.ndarray:
        """The control points as given, a read-only array of shape ``(n1, ..., dim)``."""
        return _readonly(self._s.control_points)

    @property
    def weights(self):
        """The weights as given (shape ``(n1, ...)``, read-only), or None for a polynomial spline."""
        w = self._s.weights
        return None if w is None else _readonly(w)

    @property
    def rational(self) -> bool:
        """True when the spline has weights (a NURBS)."""
        return self._s.rational

    @property
    def closed(self):
        """Closed (periodic) per direction."""
        return self._per_dir(self._s.closed)

    @property
    def domain(self):
        """Parametric domain: ``(lo, hi)`` for a curve, one pair per direction otherwise."""
        return self._per_dir([tuple(d) for d in self._s.domain])

    @property
    def dim(self) -> int:
        """Physical dimension of the control points."""
        return self._s.dim

    @property
    def shape(self) -> tuple:
        """Number of control points per direction."""
        return tuple(self._s.control_points.shape[:-1])

    def _repr_mimebundle_(self, include=None, exclude=None):
        """In a notebook: an interactive 3-D view (extra ``bsolid[jupyter]``),
        and the still picture (PNG) where scripts do not run."""
        from .viewer.notebook import mimebundle

        return mimebundle(self, include, exclude)

    def __repr__(self):
        dom = self._s.domain
        fmt = lambda d: f"[{d[0]:g}, {d[1]:g}]"
        parts = [
            f"shape={self.shape}",
            f"dim={self.dim}",
            f"degree={self.degree}",
            f"domain={' x '.join(fmt(d) for d in dom)}",
        ]
        if self.rational:
            parts.append("rational")
        if any(self._s.closed):
            parts.append(f"closed={self.closed}")
        return f"{type(self).__name__}({', '.join(parts)})"

    # ----- evaluation ---------------------------------------------------
    def _params(self, params, name="params"):
        p = as_float_array(params, name)
        nd = self._NDIR
        if nd == 1:
            lead = p.shape
            return p.reshape(-1, 1), lead
        if p.ndim == 0 or p.shape[-1] != nd:
            raise ValueError(f"{name} must have shape (..., {nd}) for a {type(self).__name__}, got shape {p.shape}")
        return p.reshape(-1, nd), p.shape[:-1]

    def evaluate(self, params) -> np.ndarray:
        """Points of the spline at the given parameters.

        Parameters
        ----------
        params : array_like, shape (..., ndir)
            One row of parameters per point (for a curve, any shape of ``t`` values).

        Returns
        -------
        ndarray, shape (..., dim)

        Raises
        ------
        ValueError
            A parameter outside the domain, or not finite.
        """
        p, lead = self._params(params)
        return self._s.evaluate(p).reshape(*lead, self.dim)

    def __call__(self, *args) -> np.ndarray:
        """``r(u)``, ``r(u, v)`` or ``r(u, v, w)``, broadcasting the arguments as numpy does.

        Returns an array of shape ``broadcast_shape + (dim,)``.
        """
        nd = self._NDIR
        if len(args) != nd:
            raise TypeError(f"{type(self).__name__} takes {nd} parameter argument(s) ({', '.join(_NAMES[:nd])}), got {len(args)}")
        arrs = [as_float_array(a, _NAMES[d]) for d, a in enumerate(args)]
        try:
            arrs = np.broadcast_arrays(*arrs)
        except ValueError as exc:
            raise ValueError(f"parameters {', '.join(_NAMES[:nd])} do not broadcast together: {exc}") from None
        lead = arrs[0].shape
        p = np.stack([a.ravel() for a in arrs], axis=-1)
        return self._s.evaluate(np.ascontiguousarray(p)).reshape(*lead, self.dim)

    def _deriv(self, deriv):
        nd = self._NDIR
        if nd == 1 and not isinstance(deriv, (list, tuple, np.ndarray)):
            return [as_int(deriv, "deriv")]
        if not isinstance(deriv, (list, tuple, np.ndarray)):
            raise TypeError(f"deriv must be a sequence of {nd} integers for a {type(self).__name__}, got {type(deriv).__name__} {deriv!r}")
        return [as_int(k, f"deriv[{d}]") for d, k in enumerate(deriv)]

    def derivative(self, params, deriv) -> np.ndarray:
        """A mixed partial derivative at the given parameters.

        Parameters
        ----------
        params : array_like, shape (..., ndir)
        deriv : int (curve) or sequence of ndir ints
            The order per direction: ``(1, 0, 0)`` is ``dr/du``, ``(1, 1, 0)`` is
            ``d^2 r / du dv``. Rational splines use the quotient rule
            (Piegl & Tiller A4.4, generalised). At an interior knot the
            derivative is the one of the span to the right.

        Returns
        -------
        ndarray, shape (..., dim)
        """
        d = self._deriv(deriv)
        p, lead = self._params(params)
        return self._s.derivative(p, d).reshape(*lead, self.dim)

    def jacobian(self, params) -> np.ndarray:
        """The Jacobian matrix ``J[..., i, j] = d x_i / d u_j``.

        Returns
        -------
        ndarray, shape (..., dim, ndir)
        """
        p, lead = self._params(params)
        return self._s.jacobian(p).reshape(*lead, self.dim, self._NDIR)

    def basis_functions(self, params, deriv=0) -> "BasisFunctions":
        """The non-zero basis functions at the given parameters, with the
        indices of the control points they belong to (the spline's own basis,
        as isogeometric analysis uses it: ``bsolid.iga``).

        At each point, ``prod(degree + 1)`` functions are non-zero: the tensor
        products of the ``degree + 1`` B-splines of the span in each direction
        (Piegl & Tiller A2.3), in C order (``u`` slowest). For a rational
        spline they are the rational functions

        .. math:: R_A = \\frac{w_A N_A}{\\sum_B w_B N_B},

        whose derivatives follow from the Leibniz rule of ``w_A N_A = R_A W``
        (Piegl & Tiller eq. 4.8, in each direction). So
        ``(values * control_points.reshape(-1, dim)[indices].T).sum(-1)``
        is the point, and with derivatives the derivative: the same numbers
        as :meth:`evaluate` and :meth:`derivative` to rounding. At an
        interior knot the span to the right applies (as for
        :meth:`derivative`).

        Parameters
        ----------
        params : array_like, shape (..., ndir)
            As for :meth:`evaluate`.
        deriv : int, default 0
            The highest total order of derivatives.

        Returns
        -------
        BasisFunctions
            ``indices`` int64 of shape ``(..., nb)``: flat (C order) indices
            into the control net, ``control_points.reshape(-1, dim)``; for a
            closed direction those of the user's control points (wrapped).
            ``values`` of shape ``(..., nb)`` for ``deriv=0``, else
            ``(..., k, nb)`` with the ``k`` derivative orders of total order
            up to ``deriv`` in the order of
            :func:`bsolid.iga.derivative_orders` (for a solid and ``deriv=1``:
            the value, d/du, d/dv, d/dw).

        Raises
        ------
        ValueError
            A parameter outside the domain or not finite, a negative ``deriv``.

        Examples
        --------
        >>> import numpy as np, bsolid
        >>> c = bsolid.BSplineCurve([[0, 0], [1, 2], [2, 0]], degree=2)
        >>> idx, val = c.basis_functions([0.5])
        >>> idx.tolist(), val.tolist()
        ([[0, 1, 2]], [[0.25, 0.5, 0.25]])
        >>> bool(np.allclose(val @ c.control_points[idx[0]], c([0.5])))
        True
        """
        p, lead = self._params(params)
        k = as_int(deriv, "deriv")
        idx, val, _ = self._s.basis_functions(p, k)
        nb = idx.shape[-1]
        if k == 0:
            return BasisFunctions(idx.reshape(*lead, nb), val.reshape(*lead, nb))
        return BasisFunctions(idx.reshape(*lead, nb), val.reshape(*lead, val.shape[1], nb))

    def evaluate_grid(self, *grids, deriv=None, out=None) -> np.ndarray:
        """Points (or one mixed derivative) on the tensor grid of 1-D parameter arrays.

        Evaluated by the separable method: one basis matrix per direction,
        contracted one axis at a time, never point by point.

        Parameters
        ----------
        *grids : ndir 1-D array_like
            Parameter values per direction.
        deriv : sequence of ndir ints, optional
        out : ndarray, optional
            Where to write the result: a C-contiguous, writable float64 array
            of shape ``(len(grids[0]), ..., dim)``, for instance an
            ``np.memmap`` for a grid that does not fit in memory. It is
            written in blocks of rows of ``u``, in order (slab by slab), and
            no memory is allocated for the result, so the size limit of
            ``bsolid.set_limits`` does not apply to it (it still applies to
            the working memory of each block). An array of another
            shape or dtype, read-only or strided, is a ValueError before any
            work.

        Returns
        -------
        ndarray, shape (len(grids[0]), ..., dim)
            A new array, or ``out`` itself when given.
        """
        arrs = self._grid_arrays(grids)
        return self._s.evaluate_grid(arrs, None if deriv is None else self._deriv(deriv), out)

    def _grid_arrays(self, grids):
        """One float64 1-D array of parameters per direction (``evaluate_grid``'s
        and ``bsolid.dask``'s argument rule)."""
        nd = self._NDIR
        if len(grids) != nd:
            raise TypeError(f"evaluate_grid of a {type(self).__name__} takes {nd} parameter array(s), got {len(grids)}")
        arrs = []
        for d, g in enumerate(grids):
            a = as_float_array(g, _NAMES[d])
            if a.ndim != 1:
                raise ValueError(f"{_NAMES[d]} must be a 1-D array of parameters, got shape {a.shape}")
            arrs.append(a)
        return arrs

    # ----- sampling and meshing -------------------------------------------
    def _counts(self, plot_points):
        nd = self._NDIR
        if plot_points is None:
            return [None] * nd
        return per_direction(plot_points, nd, "plot_points", scalar=lambda v, n: None if v is None else as_int(v, n, minimum=0))

    # ----- refinement (geometry unchanged) --------------------------------
    def _direction(self, direction):
        """A direction named "u", "v", "w" (or 0, 1, 2) as an axis index."""
        nd = self._NDIR
        if isinstance(direction, str):
            if direction not in _NAMES[:nd] or len(direction) != 1:
                raise ValueError(f"direction must be one of {list(_NAMES[:nd])} (or 0 to {nd - 1}), got {direction!r}")
            return _NAMES.index(direction)
        return as_int(direction, "direction")

    def _by_direction(self, method, value, kw, *, exactly_one=False):
        """``(axis, value)`` pairs, u first, from a curve's positional ``value``
        or the ``u=``/``v=``/``w=`` keywords (docs/api.md, "Directions")."""
        nd, cls = self._NDIR, type(self).__name__
        names = _NAMES[:nd]
        given = [(d, x) for d, x in enumerate(kw) if x is not None]
        for d, _ in given:
            if d >= nd:
                raise TypeError(f"{method}() of a {cls} takes {', '.join(f'{n}=' for n in names)}, got {_NAMES[d]}=")
        if value is not None:
            if nd > 1:
                raise TypeError(
                    f"{method}() of a {cls} takes the direction as a keyword, e.g. {method}({names[0]}=...); got a positional value {value!r}"
                )
            if given:
                raise TypeError(f"{method}() of a curve takes the value alone or u=, not both")
            given = [(0, value)]
        if not given:
            what = "a value" if nd == 1 else "one of " + ", ".join(f"{n}=" for n in names)
            raise TypeError(f"{method}() needs {what}")
        if exactly_one and len(given) > 1:
            raise TypeError(f"{method}() takes one direction at a time, got {', '.join(f'{_NAMES[d]}=' for d, _ in given)}")
        return given

    def insert_knot(self, value=None, /, times=1, *, u=None, v=None, w=None):
        """Insert one knot ``times`` times, per direction.

        ``curve.insert_knot(0.5)``; ``solid.insert_knot(u=0.5, w=0.2, times=2)``
        inserts 0.5 in u and 0.2 in w, twice each. The geometry is unchanged
        (Boehm's algorithm in the one-pass form of Piegl & Tiller A5.4). A
        closed direction stays closed: every periodic image of the knot is
        inserted.

        Raises
        ------
        ValueError
            A value outside the domain, a negative ``times``, or a resulting
            multiplicity above the degree.
        """
        times = as_int(times, "times")
        out = self
        for d, x in self._by_direction("insert_knot", value, (u, v, w)):
            name = "value" if value is not None else _NAMES[d]
            a = as_float_array(x, name)
            if a.ndim != 0:
                raise TypeError(f"{name} must be one number, got shape {a.shape}; use refine() for several")
            out = _wrap(out._s.insert_knot(d, float(a), times))
        return out

    def refine(self, values=None, /, *, u=None, v=None, w=None):
        """Insert many knots, per direction, in one pass each (Piegl & Tiller A5.4).

        ``curve.refine([0.2, 0.4])``; ``solid.refine(u=[0.2, 0.4], w=[0.5])``.
        Each list is a set: a value listed k times is inserted k times; the
        order does not matter. The geometry is unchanged.
        """
        out = self
        for d, x in self._by_direction("refine", values, (u, v, w)):
            name = "values" if values is not None else _NAMES[d]
            a = as_float_array(x, name)
            if a.ndim > 1:
                raise ValueError(f"{name} must be a flat sequence of numbers, got shape {a.shape}")
            out = _wrap(out._s.refine(d, a.reshape(-1).tolist()))
        return out

    def elevate_degree(self, times=None, /, *, u=None, v=None, w=None):
        """Raise the degree, per direction: ``curve.elevate_degree()`` (by one),
        ``curve.elevate_degree(2)``, ``solid.elevate_degree(v=1)``, ``solid.elevate_degree(u=1, w=2)``.

        The geometry is unchanged, to rounding for any knot spacing: each new
        control point is a convex combination of the old ones (blossoms by
        knot insertion; docs/accuracy.md). An unclamped open direction comes back clamped
        at its domain ends; a closed direction stays closed.
        """
        if self._NDIR == 1 and times is None and u is None:
            times = 1
        out = self
        for d, x in self._by_direction("elevate_degree", times, (u, v, w)):
            out = _wrap(out._s.elevate_degree(d, as_int(x, "times" if times is not None else _NAMES[d])))
        return out

    def split(self, value=None, /, *, u=None, v=None, w=None):
        """Split at a parameter strictly inside the domain into two splines over
        ``[lo, value]`` and ``[value, hi]``, clamped there: ``curve.split(0.3)``,
        ``solid.split(u=0.3)`` (one direction per call)."""
        ((d, x),) = self._by_direction("split", value, (u, v, w), exactly_one=True)
        a, b = self._s.split(d, float(as_float_array(x, "value" if value is not None else _NAMES[d])))
        return _wrap(a), _wrap(b)

    def restrict(self, domain=None, /, *, u=None, v=None, w=None):
        """The part of the spline over a sub-domain, per direction:
        ``curve.restrict((0.2, 0.8))``, ``solid.restrict(u=(0.2, 0.8), w=(0.0, 0.5))``;
        the directions not given are kept whole. The parametrisation is kept (no
        renormalisation)."""
        bounds = [None] * self._NDIR
        for d, b in self._by_direction("restrict", domain, (u, v, w)):
            name = "domain" if domain is not None else _NAMES[d]
            arr = as_float_array(b, name)
            if arr.shape != (2,):
                raise ValueError(f"{name} must be a (lo, hi) pair, got shape {arr.shape}")
            bounds[d] = (float(arr[0]), float(arr[1]))
        return _wrap(self._s.restrict(bounds))

    def reverse(self, *, u=None, v=None, w=None):
        """The same geometry traversed backwards, ``r'(u) = r(lo + hi - u)``:
        ``curve.reverse()``, ``solid.reverse(u=True)``, ``solid.reverse(u=True, w=True)``."""
        if self._NDIR == 1 and u is None and v is None and w is None:
            u = True
        out = self
        for d, flag in self._by_direction("reverse", None, (u, v, w)):
            if as_bool(flag, _NAMES[d]):
                out = _wrap(out._s.reverse(d))
        return out

    def swap(self, d1, d2):
        """Exchange two parametric directions ("u", "v", "w"): their knots, degrees and net axes."""
        return _wrap(self._s.swap(self._direction(d1), self._direction(d2)))

    def clamped(self):
        """The same geometry with every direction open and clamped at its domain ends
        (a closed direction becomes an open one over one period)."""
        return _wrap(self._s.clamped())

    # ----- affine maps ------------------------------------------------------
    def transform(self, matrix):
        """Apply an affine map to the control points: a ``dim x dim`` linear matrix
        or a ``(dim+1) x (dim+1)`` affine one with last row ``(0, ..., 0, 1)``.
        Weights are unchanged, so the map is exact for NURBS too."""
        m = as_float_array(matrix, "matrix")
        if m.ndim != 2:
            raise ValueError(f"matrix must be 2-D, got shape {m.shape}")
        a, b = _core.split_affine(self.dim, m.shape[0], m.shape[1], m.ravel().tolist())
        return _wrap(self._s.affine(a, b))

    def translate(self, vector):
        """Move by ``vector`` (length dim)."""
        v = as_float_array(vector, "vector")
        if v.shape != (self.dim,):
            raise ValueError(f"vector must have {self.dim} components, got shape {v.shape}")
        return _wrap(self._s.affine(np.eye(self.dim).ravel().tolist(), v.tolist()))

    def scale(self, factor, center=None):
        """Scale by ``factor`` (one number or one per coordinate) about ``center`` (default the origin)."""
        f = np.broadcast_to(as_float_array(factor, "factor"), (self.dim,)).astype(float)
        c = np.zeros(self.dim) if center is None else as_float_array(center, "center")
        if c.shape != (self.dim,):
            raise ValueError(f"center must have {self.dim} components, got shape {c.shape}")
        return _wrap(self._s.affine(np.diag(f).ravel().tolist(), (c - f * c).tolist()))

    def rotate(self, angle, axis=None, center=None):
        """Rotate by ``angle`` radians (right-handed) about ``axis`` through ``center``.

        In the plane (dim 2) give no axis; in space (dim 3) ``axis`` defaults to z.
        """
        if self.dim == 3 and axis is None:
            axis = (0.0, 0.0, 1.0)
        ax = None if axis is None else as_float_array(axis, "axis").ravel().tolist()
        r = np.array(_core.rotation_matrix(self.dim, float(as_float_array(angle, "angle")), ax)).reshape(self.dim, self.dim)
        c = np.zeros(self.dim) if center is None else as_float_array(center, "center")
        if c.shape != (self.dim,):
            raise ValueError(f"center must have {self.dim} components, got shape {c.shape}")
        return _wrap(self._s.affine(r.ravel().tolist(), (c - r @ c).tolist()))

    # ----- extraction ---------------------------------------------------------
    def iso(self, *, u=None, v=None, w=None):
        """The exact spline with one direction fixed: ``solid.iso(u=0.5)`` is a
        surface in (v, w), ``surface.iso(v=0.2)`` a curve in u (the net
        contracted with the basis at the value). A curve has none (a ValueError):
        evaluate it instead."""
        ((d, x),) = self._by_direction("iso", None, (u, v, w), exactly_one=True)
        return _wrap(self._s.iso(d, float(as_float_array(x, _NAMES[d]))))

    def boundary(self):
        """The boundary as exact splines, in the order u0, u1, v0, v1, w0, w1:
        six ``BSplineSurface`` faces of a solid, four ``BSplineCurve`` edges of a surface.

        Face ``u0`` is ``iso(u=u_lo)``, parametrised by the remaining directions in order."""
        return [_wrap(f) for f in self._s.boundary()]


def _wrap(core):
    """A Python face for a core spline, by its number of directions."""
    cls = {1: BSplineCurve, 2: BSplineSurface, 3: BSplineSolid}[core.ndir]
    obj = cls.__new__(cls)
    object.__setattr__(obj, "_s", core)
    return obj


def _rebuild_from_net(cls, state):
    """A spline from :meth:`_TensorProduct._net_state` (pickles, files)."""
    obj = object.__new__(cls)
    core = _core.TensorSpline.from_homogeneous(
        int(state["dim"]), [int(p) for p in state["degree"]], [[float(x) for x in k] for k in state["knots"]],
        [int(n) for n in state["n"]], [bool(c) for c in state["closed"]], bool(state["rational"]),
        np.ascontiguousarray(state["net"], dtype=np.float64), float(state["weight_scale"]),
    )
    if core.ndir != cls._NDIR:
        raise ValueError(f"{cls.__name__} needs {cls._NDIR} directions, got {core.ndir}")
    object.__setattr__(obj, "_s", core)
    return obj


def _rebuild(cls, control_points, degree, knots, weights, closed):
    if cls._NDIR == 1:
        knots = list(knots)
    else:
        knots = [list(k) for k in knots]
    return cls(control_points, degree=degree, knots=knots, weights=weights, closed=closed)


class BSplineCurve(_TensorProduct):
    """A B-spline or NURBS curve ``r(u)`` in any dimension (Mathematica's ``BSplineCurve``).

    Parameters
    ----------
    control_points : array_like, shape (n, dim)
    degree : int, optional
        Default 3, lowered to ``n - 1`` for fewer points (SplineDegree); with
        ``knots`` given and no degree, ``len(knots) - n - 1``.
    knots : sequence of float, optional
        ``n + degree + 1`` non-decreasing knots (SplineKnots); default clamped
        uniform on [0, 1]. Stored as given, never renormalised.
    weights : array_like, shape (n,), optional
        Positive weights (SplineWeights); None for a polynomial curve.
    closed : bool
        A periodic curve over the wrapped control polygon (SplineClosed), with
        uniform periodic knots on [0, 1] by default.

    Examples
    --------
    >>> import numpy as np, bsolid
    >>> c = bsolid.BSplineCurve([[0, 0], [1, 1], [2, -1], [3, 0], [4, -2], [5, 1]])
    >>> c
    BSplineCurve(shape=(6,), dim=2, degree=3, domain=[0, 1])
    >>> c(0.0), c(1.0)
    (array([0., 0.]), array([5., 1.]))
    >>> c.evaluate([0.0, 0.5, 1.0]).shape
    (3, 2)
    """

    _NDIR = 1
    __slots__ = ()

    def sample(self, plot_points=None, per_span=None):
        """Points along the curve, (N, dim): ``plot_points`` equally spaced
        parameters, or by default every knot plus a few samples (``per_span``)
        in every span, by the same rule as :meth:`BSplineSurface.mesh`."""
        ps = None if per_span is None else as_int(per_span, "per_span", minimum=0)
        (t,) = self._s.sample_parameters(self._counts(plot_points), ps)
        return self.evaluate(t)

    def evaluate_grid(self, u, *, deriv=None, out=None):  # noqa: D102 - same as the base, one direction
        return super().evaluate_grid(u, deriv=deriv, out=out)

    evaluate_grid.__doc__ = _TensorProduct.evaluate_grid.__doc__

    def derivative(self, params, deriv=1) -> np.ndarray:  # noqa: D102
        return super().derivative(params, deriv)

    derivative.__doc__ = _TensorProduct.derivative.__doc__


def _mesh(spline, plot_points, per_span=None):
    from .mesh import _from_dict

    ps = None if per_span is None else as_int(per_span, "per_span", minimum=0)
    d = spline._s.mesh(spline._counts(plot_points), ps)
    data = {"uvw" if spline._NDIR == 3 else "uv": d["params"]}
    if "det" in d:
        data["det_J"] = d["det"]
    m = _from_dict(d, data)
    return m


class BSplineSurface(_TensorProduct):
    """A B-spline or NURBS surface ``r(u, v)`` (Mathematica's ``BSplineSurface``).

    Parameters
    ----------
    control_points : array_like, shape (n1, n2, dim)
        A flat surface has ``dim = 2`` (the paper's ring, Fig. 4 left).
    degree, knots, weights, closed
        As for :class:`BSplineCurve`, each either one value for both
        directions or one per direction.

    Examples
    --------
    >>> import numpy as np, bsolid
    >>> pts = [[[i, j, (i * j) % 3] for j in range(4)] for i in range(5)]
    >>> s = bsolid.BSplineSurface(pts, degree=(2, 3))
    >>> s
    BSplineSurface(shape=(5, 4), dim=3, degree=(2, 3), domain=[0, 1] x [0, 1])
    >>> s(0.0, 1.0)  # a clamped spline interpolates its corner points
    array([0., 3., 0.])
    """

    _NDIR = 2
    __slots__ = ()

    def mesh(self, plot_points=None, per_span=None):
        """The surface sampled as a :class:`~bsolid.mesh.QuadMesh`.

        ``plot_points``: one count or one per direction, equally spaced over the
        domain as the paper's PlotPoints; by default every knot plus a few samples
        (``per_span``, default ``ceil(24 / spans)`` in [2, 8]) in every span of a
        curved direction, so mesh lines follow the knots."""
        return _mesh(self, plot_points, per_span)


class BSplineSolid(_TensorProduct):
    """A B-spline or NURBS solid ``r(u, v, w)``: the paper's ``BSplineSolid[pts, options]``.

    Parameters
    ----------
    control_points : array_like, shape (n1, n2, n3, dim)
        ``control_points[i, j, k]`` is the paper's ``p_ijk``; axis 0 runs along u.
    degree : int or (int, int, int), optional
        SplineDegree. Default 3, lowered to ``n - 1`` in a direction with fewer points.
    knots : sequence, optional
        SplineKnots: one knot vector for all directions or one per direction.
    weights : array_like, shape (n1, n2, n3), optional
        SplineWeights, positive.
    closed : bool or (bool, bool, bool)
        SplineClosed per direction.

    Examples
    --------
    The paper's first example (In[34]) and its NURBS variant (In[38]):

    >>> import numpy as np, bsolid
    >>> g = np.arange(-1, 1.01, 0.5)
    >>> pts = [[[(u, 1/(1+u*u+v*v), 1/(1+u*u+w*w)) for w in g] for v in g] for u in g]
    >>> w1 = np.array([1, 1, 0.25, 1, 1])
    >>> W = w1[:, None, None] * w1[None, :, None] * w1[None, None, :]
    >>> solid = bsolid.BSplineSolid(pts, degree=2, weights=W)
    >>> solid
    BSplineSolid(shape=(5, 5, 5), dim=3, degree=(2, 2, 2), domain=[0, 1] x [0, 1] x [0, 1], rational)
    >>> solid.evaluate([[0.1, 0.5, 0.9]]).shape
    (1, 3)
    >>> np.array_equal(solid(0.1, 0.5, 0.9), solid.evaluate([0.1, 0.5, 0.9]))
    True
    >>> solid.jacobian([[0.1, 0.5, 0.9]]).shape
    (1, 3, 3)
    """

    _NDIR = 3
    __slots__ = ()

    def mesh(self, plot_points=None, per_span=None):
        """The solid sampled as a :class:`~bsolid.mesh.HexMesh`, with point data
        ``"uvw"`` (parameters) and ``"det_J"``.

        ``plot_points``: one count or one per direction (the paper's PlotPoints,
        equally spaced); by default every knot plus a few samples (``per_span``)
        in every span of a curved direction. Closed directions merge their seam
        and collapsed faces are welded, so the boundary of a closed solid is
        watertight."""
        return _mesh(self, plot_points, per_span)

    # ----- analysis -----------------------------------------------------------
    def volume(self) -> float:
        """The volume, the integral of ``|det J|`` by Gauss quadrature over knot spans:
        exact (2p + 1 points per span) for polynomial solids; for rational ones the
        rule is refined until two successive values agree to 1e-15 relative."""
        return self._s.volume_centroid()[0]

    def centroid(self) -> np.ndarray:
        """The centre of mass of the solid of unit density (same quadrature as :meth:`volume`)."""
        return np.array(self._s.volume_centroid()[1])

    def quadrature(self, points_per_span=None) -> Quadrature:
        """A composite Gauss rule over the solid: a :class:`Quadrature`
        ``(params, points, weights)`` with weights ``w_gauss |det J|``, so that
        ``sum f(points) * weights`` integrates f.

        ``points_per_span``: one count or one per direction; default ``2 p + 1``
        per direction (plus 6 for a rational solid)."""
        nq = None
        if points_per_span is not None:
            nq = [as_int(k, "points_per_span", minimum=0) for k in np.broadcast_to(np.asarray(points_per_span, dtype=object), (3,))]
        return Quadrature(*self._s.quadrature(nq))

    def integrate(self, f, points_per_span=None):
        """The integral of ``f`` over the solid: ``f`` takes points of shape (N, 3)
        and returns (N,) or (N, k) values (vectorised, called once)."""
        rule = self.quadrature(points_per_span)
        pts, w = rule.points, rule.weights
        vals = np.asarray(f(pts), dtype=float)
        if vals.shape[:1] != (len(w),):
            raise ValueError(f"f must return one value (or row) per point, got shape {vals.shape} for {len(w)} points")
        return np.tensordot(w, vals, axes=(0, 0))

    def jacobian_determinant(self, params) -> np.ndarray:
        """``det J`` at each row of ``params`` (shape (..., 3)) -> (...,)."""
        p, lead = self._params(params)
        return self._s.jacobian_determinant(p).reshape(lead)

    def validity_report(self, samples=4) -> "ValidityReport":
        """Sample ``det J`` in every knot-span cell (``samples^3`` interior Gauss
        points, plus corners, edge and face midpoints) and report folded cells
        (``det J`` changes sign or vanishes inside) and degenerate ones (``det J``
        vanishes on the cell boundary, like a collapsed axis or pole)."""
        from .analysis import ValidityReport

        return ValidityReport._from_core(self._s.validity(as_int(samples, "samples", minimum=0)))

    def is_valid(self) -> bool:
        """True when no knot-span cell is folded (see :meth:`validity_report`)."""
        return self.validity_report().valid

    def invert(self, points, tol=None) -> Inversion:
        """Parameters of physical points, by Newton's method from the nearest
        samples of a grid (4 per knot span), kept inside the domain.

        Returns
        -------
        Inversion
            ``params`` (..., 3): the parameters found; for a point outside the
            solid, those of the closest point the iteration reached.
            ``converged`` (...,) bool: ``|r(params) - point| <= tol``.
            ``distance`` (...,): ``|r(params) - point|``.

        ``tol`` defaults to ``1e-12`` times the size of the control net."""
        pts = as_float_array(points, "points")
        if pts.ndim == 0 or pts.shape[-1] != 3:
            raise ValueError(f"points must have shape (..., 3), got shape {pts.shape}")
        lead = pts.shape[:-1]
        params, conv, dist = self._s.invert(pts.reshape(-1, 3), None if tol is None else float(tol))
        return Inversion(params.reshape(*lead, 3), np.array(conv, dtype=bool).reshape(lead), dist.reshape(lead))

    def voxelize(self, pitch=None, shape=None, *, tol=None) -> "Voxels":
        """Occupancy of the solid on a world-space grid of voxel centres over
        its control net's bounding box, in memory: ``pitch`` (one size, or one
        per axis) or ``shape`` (voxels per axis), one of them. A voxel is
        inside when an inversion of its centre converges (to ``tol``) at
        parameters in the domain, as ``contains`` says, found without
        inverting most centres (docs/scale.md, "Voxelising").

        Returns :class:`~bsolid.analysis.Voxels`: ``occupancy`` (a numpy bool
        array), ``origin`` (the first voxel's centre) and ``pitch``. A grid
        above the size limit is refused before any work;
        ``bsolid.dask.voxelize`` computes it in chunks.

        >>> from bsolid import shapes
        >>> vox = shapes.torus().voxelize(shape=(40, 40, 14))
        >>> vox.occupancy.shape, round(float(vox.occupancy.mean()), 3)
        ((40, 40, 14), 0.55)
        """
        from .analysis import _voxelize

        return _voxelize(self, pitch, shape, tol)

    def contains(self, points, tol=None) -> np.ndarray:
        """Whether each point lies in the solid (boundary included): inversion converges."""
        return self.invert(points, tol).converged

    def edges(self):
        """The twelve boundary curves: four along u (at (v, w) = (v0, w0), (v1, w0),
        (v0, w1), (v1, w1)), then four along v (at (u, w) in the same pattern),
        then four along w (at (u, v))."""
        return [_wrap(e) for e in self._s.edges()]


def basis(degree, knots, index, t, deriv=0):
    """The ``index``-th B-spline basis function (or a derivative) at ``t``;
    several functions at once for an array of indices.

    Mathematica's ``BSplineBasis[{degree, knots}, index, t]``: ``index`` counts
    from 0, there are ``len(knots) - degree - 1`` functions, each is zero
    outside ``[knots[0], knots[-1]]``, and at the last knot the last non-empty
    span applies, so a clamped basis is not zero there. Values come from
    Piegl & Tiller A2.2 / A2.3.

    Parameters
    ----------
    degree : int
    knots : sequence of float
        Non-decreasing; end values repeated at most ``degree + 1`` times,
        interior ones at most ``degree`` times.
    index : int or array_like of int
        Counts from 0.
    t : float or array_like
    deriv : int, default 0
        Derivative order (from the right at interior knots).

    Returns
    -------
    float or ndarray
        Of shape ``index.shape + t.shape``: ``basis(p, U, [0, 1, 2], t)[j]``
        is the function ``j`` at every ``t`` (a float for one index and one ``t``).

    Examples
    --------
    >>> import bsolid
    >>> U = [0, 0, 0, 1, 2, 3, 3, 3]
    >>> bsolid.basis(2, U, 2, [0.5, 1.5, 2.5])
    array([0.125, 0.75 , 0.125])
    >>> bsolid.basis(2, U, 4, 3.0)
    1.0
    >>> bsolid.basis(2, U, range(5), 1.5)  # all five functions: they sum to 1
    array([0.   , 0.125, 0.75 , 0.125, 0.   ])
    """
    degree = as_int(degree, "degree")
    deriv = as_int(deriv, "deriv")
    k = as_float_array(knots, "knots")
    if k.ndim != 1:
        raise ValueError(f"knots must be a flat sequence of numbers, got shape {k.shape}")
    ta = as_float_array(t, "t")
    idx = np.asarray(index, dtype=object)
    if idx.ndim == 0:
        out = _core.basis_function(degree, k.tolist(), as_int(index, "index"), ta.ravel(), deriv).reshape(ta.shape)
        return float(out) if out.ndim == 0 else out
    flat = [as_int(i, f"index[{j}]") for j, i in enumerate(idx.ravel())]
    rows = [_core.basis_function(degree, k.tolist(), i, ta.ravel(), deriv) for i in flat]
    return np.array(rows, dtype=np.float64).reshape(idx.shape + ta.shape)
