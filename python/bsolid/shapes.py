"""Exact solids and the operations that build splines from others.

Circles are rational quadratic arcs with the standard weights
``cos(dθ / 2)`` (at most a quarter turn per piece), so cylinders, tori and
balls sit at their radii to a few ulps. A full turn is a closed direction
(double interior knots, periodic), a sector an open clamped one. Every
default reproduces the paper's look; every size is a parameter. The
parametrisation of each shape (which direction is radial, angular, axial) and
its exact knots and weights are in ``docs/shapes.md``.

>>> import numpy as np
>>> from bsolid import shapes
>>> c = shapes.cylinder(2.0, inner_radius=1.0)   # the paper's hollow cylinder: radii 1 and 2, height 2
>>> c
BSplineSolid(shape=(2, 8, 2), dim=3, degree=(1, 2, 1), domain=[0, 1] x [0, 1] x [0, 1], rational, closed=(False, True, False))
>>> p = c(1.0, np.linspace(0, 1, 5), 0.5)  # the outer wall, half way up
>>> np.allclose(np.hypot(p[:, 0], p[:, 1]), 2.0, rtol=0, atol=1e-15)
True
>>> round(shapes.sphere(1.0).volume(), 12) == round(4 / 3 * np.pi, 12)
True
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from . import _core
from ._convert import as_float_array, as_int
from .splines import BSplineCurve, BSplineSolid, BSplineSurface, _wrap

__all__ = ["box", "cylinder", "torus", "sphere", "extrude", "revolve", "ruled", "loft", "sweep", "helix", "helix_fit", "HelixFit"]


def _vec3(x, name):
    a = as_float_array(x, name)
    if a.shape != (3,):
        raise ValueError(f"{name} must have 3 components, got shape {a.shape}")
    return [float(v) for v in a]


def _num(x, name):
    a = as_float_array(x, name)
    if a.ndim != 0:
        raise TypeError(f"{name} must be one number, got shape {a.shape}")
    return float(a)


def _spline(x, name, kinds):
    if not isinstance(x, kinds):
        raise TypeError(f"{name} must be a {' or '.join(k.__name__ for k in kinds)}, got {type(x).__name__}")
    return x._s


def _placed(s, center):
    return s if center is None else s.translate(_vec3(center, "center"))


def box(size=(1.0, 1.0, 1.0), *, origin=(0.0, 0.0, 0.0)) -> BSplineSolid:
    """An axis-aligned box with a corner at ``origin``: trilinear, u, v, w along x, y, z."""
    return _wrap(_core.shape_box(_vec3(origin, "origin"), _vec3(size, "size")))


def cylinder(radius=2.0, *, inner_radius=0.0, height=2.0, angle=2 * math.pi, center=None) -> BSplineSolid:
    """A full cylinder about the z axis from z = 0 to ``height``; a hollow one
    (a tube) with ``inner_radius > 0``, like the paper's Fig. 7
    (``cylinder(2.0, inner_radius=1.0)``); a sector for ``angle < 2 pi``.

    u is radial (axis or inner wall to outer wall, degree 1), v angular
    (closed for a full turn), w axial (degree 1). ``center`` moves the base centre.
    """
    s = _core.shape_cylinder(_num(radius, "radius"), _num(inner_radius, "inner_radius"), _num(height, "height"), _num(angle, "angle"), 0.0)
    return _placed(_wrap(s), center)


def torus(radius=2.0, tube_radius=1.0, *, inner_tube_radius=0.0, angle=2 * math.pi, center=None) -> BSplineSolid:
    """A full torus about the z axis: the disk of ``tube_radius`` at distance
    ``radius`` from the axis, turned about it (a hollow tube with
    ``inner_tube_radius > 0``), the paper's Fig. 8. u is radial in the tube,
    v around the tube (closed, from the outer equator downwards), w around the
    z axis (closed for a full turn)."""
    s = _core.shape_torus(_num(radius, "radius"), _num(tube_radius, "tube_radius"), _num(inner_tube_radius, "inner_tube_radius"), _num(angle, "angle"))
    return _placed(_wrap(s), center)


def sphere(radius=1.0, *, inner_radius=0.0, center=None) -> BSplineSolid:
    """A full ball (a spherical shell with ``inner_radius > 0``). u is radial,
    v polar from the north to the south pole, w azimuthal (closed). The poles
    and, for a ball, the centre are collapsed faces."""
    return _placed(_wrap(_core.shape_sphere(_num(radius, "radius"), _num(inner_radius, "inner_radius"))), center)


def extrude(surface, vector=(0.0, 0.0, 1.0)):
    """The solid swept by ``surface`` moved along ``vector`` (a curve gives a
    surface). Points in the plane are lifted to z = 0. The new last direction
    is linear, knots [0, 0, 1, 1]."""
    return _wrap(_core.op_extrude(_spline(surface, "surface", (BSplineCurve, BSplineSurface)), _vec3(vector, "vector")))


def revolve(surface, axis_point=(0.0, 0.0, 0.0), axis_direction=(0.0, 0.0, 1.0), angle=2 * math.pi):
    """The solid swept by ``surface`` turning by ``angle`` (right-handed) about
    the axis through ``axis_point`` along ``axis_direction`` (a curve gives a
    surface). The new last direction is the exact arc, closed for a full turn."""
    s = _spline(surface, "surface", (BSplineCurve, BSplineSurface))
    return _wrap(_core.op_revolve(s, _vec3(axis_point, "axis_point"), _vec3(axis_direction, "axis_direction"), _num(angle, "angle")))


def ruled(surface_a, surface_b):
    """The solid between two matching surfaces (same degrees, knots, closedness),
    linear in the new last direction: w = 0 on ``surface_a``, w = 1 on ``surface_b``."""
    kinds = (BSplineCurve, BSplineSurface)
    return _wrap(_core.op_ruled(_spline(surface_a, "surface_a", kinds), _spline(surface_b, "surface_b", kinds)))


def loft(surfaces, degree=3, params=None):
    """The solid through matching ``surfaces`` in order: interpolation of
    ``degree`` (lowered to ``len - 1``) in the new last direction at ``params``
    (default chord-length averages on [0, 1]), with averaged knots
    (Piegl & Tiller eq. 9.8). Every section is reproduced exactly."""
    items = list(surfaces)
    cores = [_spline(s, f"surfaces[{i}]", (BSplineCurve, BSplineSurface)) for i, s in enumerate(items)]
    p = None if params is None else as_float_array(params, "params").ravel().tolist()
    return _wrap(_core.op_loft(cores, as_int(degree, "degree"), p))


def sweep(section, path, sections=None):
    """``section`` (a surface in its own x, y, z) swept along the curve ``path``:
    copies of the section in rotation-minimising frames (x along the normal, y
    along the binormal, z along the tangent) at ``sections`` path parameters,
    lofted cubically at those parameters. Exact at the copies, an
    approximation between them; ``sections`` defaults to 8 per path knot span."""
    path_core = _spline(path, "path", (BSplineCurve,))
    if sections is None:
        k = np.asarray(path.knots)
        spans = int(np.count_nonzero(np.diff(k[path.degree:len(k) - path.degree]) > 0))
        sections = max(8, 8 * spans + 1)
    return _wrap(_core.op_sweep(_spline(section, "section", (BSplineSurface,)), path_core, as_int(sections, "sections")))


class HelixFit(NamedTuple):
    """What :func:`helix_fit` returns: the ``solid`` and the largest
    ``deviation`` from the true helical solid that was measured."""

    solid: BSplineSolid
    deviation: float


def helix_fit(radius=2.0, tube_radius=0.5, *, inner_tube_radius=0.0, pitch=2.0, turns=2.0, tolerance=1e-4, center=None) -> HelixFit:
    """The paper's solid helix (Fig. 9) with the distance to the true helical
    solid measured: a disk of ``tube_radius`` in the meridian plane turned
    about the z axis at distance ``radius`` while rising ``pitch`` per turn,
    for ``turns`` turns (a hollow tube with ``inner_tube_radius > 0``).

    No NURBS is exactly this solid: it is lofted (cubic along the helix)
    through exact rational sections, doubling their number until the largest
    distance to the true helical solid, measured at the same parameters on a
    dense grid, is at most ``tolerance``.

    Returns
    -------
    HelixFit
        ``solid`` (u radial in the tube, v around the tube, closed, w along
        the helix) and ``deviation``, the largest distance measured.

    >>> from bsolid import shapes
    >>> fit = shapes.helix_fit(tolerance=1e-3)
    >>> fit.deviation <= 1e-3
    True
    """
    s, dev = _core.shape_helix(_num(radius, "radius"), _num(tube_radius, "tube_radius"), _num(inner_tube_radius, "inner_tube_radius"),
                               _num(pitch, "pitch"), _num(turns, "turns"), _num(tolerance, "tolerance"))
    return HelixFit(_placed(_wrap(s), center), float(dev))


def helix(radius=2.0, tube_radius=0.5, *, inner_tube_radius=0.0, pitch=2.0, turns=2.0, tolerance=1e-4, center=None) -> BSplineSolid:
    """The paper's solid helix (Fig. 9), within ``tolerance`` of the true
    helical solid: :func:`helix_fit` without the measured deviation.

    >>> from bsolid import shapes
    >>> shapes.helix(tolerance=1e-3)
    BSplineSolid(shape=(2, 8, 65), dim=3, degree=(1, 2, 3), domain=[0, 1] x [0, 1] x [0, 1], rational, closed=(False, True, False))
    """
    return helix_fit(radius, tube_radius, inner_tube_radius=inner_tube_radius, pitch=pitch, turns=turns, tolerance=tolerance, center=center).solid
