"""Degenerate solids and the analysis entry points (issue 10, items 1 and 7).

A solid whose control points all lie on a plane (or a line), or a box
squashed by a singular map, is a valid spline of volume 0: ``volume()``
returns 0 (or the rounding-level value the quadrature gives) instead of
raising, so ``bsolid info`` reports it. The analysis entry points refuse bad
counts with a ValueError and never panic.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import bsolid
from bsolid import shapes

EPS = np.finfo(float).eps
BIN = [str(Path(sys.executable).parent / "bsolid")]


def _planar(rational, tilt):
    rng = np.random.default_rng(4)
    P = rng.normal(size=(4, 3, 5, 3))
    if tilt:
        P[..., 2] = 3.0 + P[..., 0] - 2.0 * P[..., 1]  # on the plane z = 3 + x - 2 y
    else:
        P[..., 2] = 0.0
    w = rng.uniform(0.5, 2.0, P.shape[:3]) if rational else None
    return bsolid.BSplineSolid(P, degree=(2, 1, 3), weights=w)


def _squashed_box():
    # a unit box mapped by a singular matrix: its image is the square [0, 2] x [0, 3] in z = 1
    return shapes.box().transform([[2, 0, 0, 0], [0, 3, 0, 0], [0, 0, 0, 1], [0, 0, 0, 1]])


def _on_a_line():
    t = np.linspace(0, 1, 27).reshape(3, 3, 3)
    return bsolid.BSplineSolid(np.stack([t, 2 * t, -t], axis=-1), degree=2)


DEGENERATE = {
    "plane z=0": lambda: _planar(False, False),
    "plane z=0, rational": lambda: _planar(True, False),
    "tilted plane": lambda: _planar(False, True),
    "tilted plane, rational": lambda: _planar(True, True),
    "squashed box": _squashed_box,
    "a line": _on_a_line,
}


@pytest.mark.parametrize("make", DEGENERATE.values(), ids=DEGENERATE.keys())
def test_volume_of_a_degenerate_solid_is_zero_to_rounding(make):
    s = make()
    size = float(np.abs(s.control_points).max())
    v = s.volume()
    assert 0.0 <= v <= 1e-13 * size**3
    c = s.centroid()
    assert c.shape == (3,) and np.isfinite(c).all()
    # the centroid of a solid without volume is the mean over the parameter box: inside the hull
    lo, hi = s.control_points.reshape(-1, 3).min(axis=0), s.control_points.reshape(-1, 3).max(axis=0)
    assert ((lo - 1e-12 <= c) & (c <= hi + 1e-12)).all()
    rep = s.validity_report()
    assert not rep.valid


def test_squashed_box_has_volume_zero_and_the_square_centre():
    s = _squashed_box()
    assert s.volume() == 0.0
    np.testing.assert_allclose(s.centroid(), [1.0, 1.5, 1.0], rtol=0, atol=1e-15)


def test_a_thin_valid_solid_keeps_its_volume_and_centroid():
    """The degeneracy test is relative to Hadamard's bound, not to the extent:
    a slender box is not degenerate."""
    s = shapes.box(size=(1e6, 1e-5, 1e-5), origin=(-3.0, 0.0, 0.0))
    assert s.volume() == pytest.approx(1e-4, rel=1e-14)
    np.testing.assert_allclose(s.centroid(), [5e5 - 3.0, 5e-6, 5e-6], rtol=1e-14)


def test_bsolid_info_reports_a_degenerate_solid(tmp_path):
    path = tmp_path / "flat.json"
    bsolid.save(path, _squashed_box())
    r = subprocess.run(BIN + ["info", str(path)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "volume 0, centroid [1.  1.5 1. ]" in r.stdout, r.stdout
    assert "not computed" not in r.stdout


# ----- the entry points that allocate in proportion to an argument ------------------


@pytest.mark.parametrize(
    "call, pattern",
    [
        (lambda s: s.validity_report(samples=0), r"samples must be (an integer of )?at least 1, got 0"),
        (lambda s: s.quadrature(10**9), r"points_per_span: the quadrature rule would need"),
        (lambda s: s.quadrature([1, 1, 10**12]), r"points_per_span: the quadrature rule would need"),
        (lambda s: s.validity_report(samples=10**7), r"samples: the det J samples would need"),
        (lambda s: s.validity_report(samples=2**62), r"samples: the det J samples would need"),
    ],
)
def test_analysis_refuses_sizes_with_a_value_error(call, pattern):
    s = shapes.torus()
    with pytest.raises(ValueError, match=pattern):
        call(s)


def test_validity_report_with_one_sample_per_direction():
    rep = shapes.torus().validity_report(samples=1)
    assert rep.valid and rep.cells == 1 * 4 * 4
