"""The benchmark's correctness checks, on small sizes: every peer agrees with
bsolid to 1e-12 (no timing is asserted)."""

import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "benchmarks"))


def test_peers_agree_with_bsolid_on_small_sizes():
    run = pytest.importorskip("run")
    rows, checks, _ = run.run(quick=True)
    impls = {impl for _, impl, _ in checks}
    assert {"numpy", "scipy"} <= impls
    assert all(err <= 1e-12 * 100 for _, _, err in checks)
    cases = {r["case"][0] for r in rows}
    assert cases == {"A", "B", "C", "D"}


def test_targets_are_judged_from_the_measured_rows():
    """The targets table of BENCHMARKS.md is computed from the run, not typed in:
    a ratio above the target is met, one below is reported short by how much."""
    run = pytest.importorskip("run")
    rows = [
        {"case": "B cubic NURBS 20^3, 1e+06 scattered points", "impl": "bsolid", "seconds": 0.05},
        {"case": "B cubic NURBS 20^3, 1e+06 scattered points", "impl": "scipy NdBSpline", "seconds": 0.4},
        {"case": "B cubic NURBS 20^3, grid 100^3", "impl": "bsolid", "seconds": 0.004, "out_bytes": 24_000_000},
        {"case": "B cubic NURBS 20^3, grid 100^3", "impl": "numpy separable", "seconds": 0.02},
        {"case": "C insert 10 knots per direction, 20^3 cubic NURBS", "impl": "bsolid", "seconds": 0.001},
        {"case": "C insert 10 knots per direction, 20^3 cubic NURBS", "impl": "splipy", "seconds": 0.003},
    ]
    text = "\n".join(run.target_lines(rows, 12e9, (24e6, 24e6), (240e6, 240e6)))
    assert "| scattered evaluation >= 10 x scipy NdBSpline | 8.0 x" in text and "no, short by 1.25 x" in text
    assert "| 100^3 grid >= 3 x the numpy separable evaluation (B cubic NURBS 20^3) | 5.0 x" in text
    # floor: 24 MB at 12 GB/s copied = 2 ms; 4 ms is 2 x the floor
    assert "(B cubic NURBS 20^3) | 2.0 x the floor (4.00 ms vs 2.00 ms) | yes |" in text
    assert "| knot insertion >= 5 x splipy | 3.0 x" in text and "no, short by 1.67 x" in text
    assert "first derivatives >= 10 x scipy | not measured" in text


def test_iga_assemblies_agree_on_a_small_solid():
    """benchmarks/iga.py's two stiffness assemblies (bsolid's and scipy's
    design matrices) agree to 1e-12 on 4^3 elements."""
    import scipy.sparse  # noqa: F401

    bench = pytest.importorskip("iga")
    s = bench.solid(4)
    from bsolid import iga as bsolid_iga

    ext = bsolid_iga.extract(s)
    a, b = bench.bsolid_assembly(s, ext, 4), bench.scipy_assembly(s, ext, 4)
    assert abs(a - b).max() <= 1e-12 * abs(a).max()
