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

import numpy as np

from . import _core
from ._convert import as_bool, as_float_array, as_int, knots_per_direction, per_direction

__all__ = ["BSplineCurve", "BSplineSurface", "BSplineSolid", "basis"]

_NAMES = "uvw"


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
        return (_rebuild, (type(self), self.control_points, self.degree, self.knots, self.weights, self.closed))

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

    def evaluate_grid(self, *grids, deriv=None) -> np.ndarray:
        """Points (or one mixed derivative) on the tensor grid of 1-D parameter arrays.

        Evaluated by the separable method: one basis matrix per direction,
        contracted one axis at a time, never point by point.

        Parameters
        ----------
        *grids : ndir 1-D array_like
            Parameter values per direction.
        deriv : sequence of ndir ints, optional

        Returns
        -------
        ndarray, shape (len(grids[0]), ..., dim)
        """
        nd = self._NDIR
        if len(grids) != nd:
            raise TypeError(f"evaluate_grid of a {type(self).__name__} takes {nd} parameter array(s), got {len(grids)}")
        arrs = []
        for d, g in enumerate(grids):
            a = as_float_array(g, _NAMES[d])
            if a.ndim != 1:
                raise ValueError(f"{_NAMES[d]} must be a 1-D array of parameters, got shape {a.shape}")
            arrs.append(a)
        return self._s.evaluate_grid(arrs, None if deriv is None else self._deriv(deriv))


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

    def evaluate_grid(self, u, *, deriv=None):  # noqa: D102 - same as the base, one direction
        return super().evaluate_grid(u, deriv=deriv)

    evaluate_grid.__doc__ = _TensorProduct.evaluate_grid.__doc__

    def derivative(self, params, deriv=1) -> np.ndarray:  # noqa: D102
        return super().derivative(params, deriv)

    derivative.__doc__ = _TensorProduct.derivative.__doc__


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


def basis(degree, knots, index, t, deriv=0):
    """The ``index``-th B-spline basis function (or a derivative) at ``t``.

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
    index : int
    t : float or array_like
    deriv : int, default 0
        Derivative order (from the right at interior knots).

    Returns
    -------
    float or ndarray of the shape of ``t``

    Examples
    --------
    >>> import bsolid
    >>> U = [0, 0, 0, 1, 2, 3, 3, 3]
    >>> bsolid.basis(2, U, 2, [0.5, 1.5, 2.5])
    array([0.125, 0.75 , 0.125])
    >>> bsolid.basis(2, U, 4, 3.0)
    1.0
    """
    degree = as_int(degree, "degree")
    index = as_int(index, "index")
    deriv = as_int(deriv, "deriv")
    k = as_float_array(knots, "knots")
    if k.ndim != 1:
        raise ValueError(f"knots must be a flat sequence of numbers, got shape {k.shape}")
    ta = as_float_array(t, "t")
    out = _core.basis_function(degree, k.tolist(), index, ta.ravel(), deriv).reshape(ta.shape)
    return float(out) if out.ndim == 0 else out
