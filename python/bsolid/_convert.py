"""Turning user input into the arrays the core expects.

Only conversion lives here: types and shapes of Python objects. Every rule
about values (finiteness, domains, knot rules, degrees) is checked by the
Rust core, which names the argument in its message.
"""

from __future__ import annotations

import numbers
import operator
from collections.abc import Sequence

import numpy as np

__all__ = ["as_float_array", "as_int", "per_direction", "as_bool"]


def as_float_array(x, name: str) -> np.ndarray:
    """`x` as a C-contiguous float64 array, or a TypeError / ValueError naming `name`.

    Ragged nesting is a ValueError; strings, None, complex numbers and other
    non-real types are a TypeError. Nothing is silently dropped (a complex
    value is not truncated to its real part).
    """
    if isinstance(x, np.ndarray) and x.dtype == np.float64:
        return np.asarray(x, order="C")
    try:
        a = np.asarray(x)
    except ValueError as exc:  # ragged nesting
        raise ValueError(f"{name} must be a rectangular array of numbers (ragged nesting): {exc}") from None
    if a.dtype.kind in "biuf":
        return np.asarray(a, dtype=np.float64, order="C")
    if a.dtype.kind == "c":
        raise TypeError(f"{name} must hold real numbers, got complex values")
    if a.dtype.kind == "O":
        # check every entry first: astype(float) would turn None into NaN
        flat = a.ravel()
        missing = object()
        bad = next((v for v in flat if not isinstance(v, numbers.Real)), missing)
        if bad is missing:
            return np.asarray(a.astype(np.float64), order="C")
        if isinstance(bad, (list, tuple, np.ndarray)):  # nested sequences of unequal length
            raise ValueError(f"{name} must be a rectangular array of numbers (ragged nesting)")
        raise TypeError(f"{name} must hold real numbers, got {type(bad).__name__} {bad!r}")
    raise TypeError(f"{name} must hold real numbers, got an array of dtype {a.dtype}")


INT64_MIN, INT64_MAX = -(2**63), 2**63 - 1


def as_int(x, name: str, minimum=None) -> int:
    """`x` as a Python int (an int, a numpy integer); bool and float are a TypeError.

    Integers outside int64, or below ``minimum``, are a ValueError naming
    ``name`` (the core takes 64-bit integers; Python's OverflowError would
    name neither the argument nor the rule).
    """
    if isinstance(x, (bool, np.bool_)):
        raise TypeError(f"{name} must be an integer, got bool {x!r}")
    try:
        v = operator.index(x)
    except TypeError:
        raise TypeError(f"{name} must be an integer, got {type(x).__name__} {x!r}") from None
    if minimum is not None and v < minimum:
        raise ValueError(f"{name} must be an integer of at least {minimum}, got {v}")
    if not INT64_MIN <= v <= INT64_MAX:
        raise ValueError(f"{name} must be an integer in [-2**63, 2**63), got {v}")
    return v


def as_bool(x, name: str) -> bool:
    """`x` as a bool; only True/False (and numpy bools) are accepted."""
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    raise TypeError(f"{name} must be True or False, got {type(x).__name__} {x!r}")


def _is_sequence(x) -> bool:
    return isinstance(x, (Sequence, np.ndarray)) and not isinstance(x, (str, bytes))


def per_direction(value, ndir: int, name: str, *, scalar) -> list:
    """One value for all directions, or a sequence of exactly `ndir` values.

    `scalar(v, label)` converts one entry; `label` names the direction in messages.
    """
    names = "uvw"
    if _is_sequence(value):
        items = list(value)
        if len(items) != ndir:
            raise ValueError(f"{name} must be one value or one per direction ({ndir}), got {len(items)} values")
        return [scalar(v, f"{name}[{d}] ({names[d]}-direction)" if ndir > 1 else name) for d, v in enumerate(items)]
    return [scalar(value, name)] * ndir


def knots_per_direction(knots, ndir: int) -> list:
    """`knots` as one float64 vector (or None) per direction.

    A flat sequence of numbers is the knot vector of every direction; a
    sequence of `ndir` sequences (or None entries) gives one per direction.
    """
    if knots is None:
        return [None] * ndir
    if not _is_sequence(knots):
        raise TypeError(f"knots must be a sequence of numbers or one per direction, got {type(knots).__name__}")
    if isinstance(knots, np.ndarray) and knots.ndim == 1:
        # one vector for every direction, converted once (no Python list of
        # its values: the core checks its length before anything else)
        return [as_float_array(knots, "knots")] * ndir
    items = list(knots)
    nested = len(items) > 0 and all(k is None or _is_sequence(k) for k in items)
    if not nested:
        vec = as_float_array(items, "knots")
        if vec.ndim != 1:
            raise ValueError(f"knots must be a flat sequence of numbers, got shape {vec.shape}")
        return [vec] * ndir
    if len(items) != ndir:
        raise ValueError(f"knots must be one knot vector or one per direction ({ndir}), got {len(items)} vectors")
    out = []
    for d, k in enumerate(items):
        if k is None:
            out.append(None)
            continue
        label = f"knots[{d}] ({'uvw'[d]}-direction)" if ndir > 1 else "knots"
        vec = as_float_array(k, label)
        if vec.ndim != 1:
            raise ValueError(f"{label} must be a flat sequence of numbers, got shape {vec.shape}")
        out.append(vec)
    return out
