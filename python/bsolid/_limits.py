"""The size limit of one request (docs/limits.md).

Every call whose output grows with a number the user gives (points, plot
points, samples, quadrature points, knot counts, turns) computes the bytes it
will allocate before it starts and refuses a request above the limit with a
ValueError naming the argument, the size and the limit. Below the limit, an
allocation the system refuses is a MemoryError.

>>> import bsolid
>>> old = bsolid.set_limits(max_bytes=1 << 20)
>>> bsolid.limits()["max_bytes"]
1048576
>>> bsolid.BSplineCurve([[0.0], [1.0]]).evaluate(__import__("numpy").zeros(10**6))
Traceback (most recent call last):
...
ValueError: params: the result (1000000 x 1 float64 values) would need 8000000 bytes, above the limit of 1048576 bytes (bsolid.set_limits(max_bytes=...) or BSOLID_MAX_BYTES raises it)
>>> _ = bsolid.set_limits(**old)
"""

from __future__ import annotations

import os

from . import _core
from ._convert import as_int

#: The limit when nothing else is set (16 GiB).
DEFAULT_MAX_BYTES = _core.DEFAULT_MAX_BYTES
#: The highest degree of any direction (constructors, elevation, files).
MAX_DEGREE = _core.MAX_DEGREE


def limits() -> dict:
    """The current limits: ``{"max_bytes": int}``."""
    return {"max_bytes": _core.max_bytes()}


def set_limits(max_bytes=None) -> dict:
    """Set the size limit of one request in bytes (process-wide).

    Returns the previous limits, so ``set_limits(**old)`` restores them.
    """
    old = limits()
    if max_bytes is not None:
        _core.set_max_bytes(as_int(max_bytes, "max_bytes", minimum=0))
    return old


def _from_environment() -> None:
    text = os.environ.get("BSOLID_MAX_BYTES")
    if text:
        try:
            value = int(text)
        except ValueError:
            raise ValueError(f"BSOLID_MAX_BYTES must be an integer number of bytes, got {text!r}") from None
        set_limits(max_bytes=value)
