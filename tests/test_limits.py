"""Limits instead of crashes (docs/limits.md): every request whose size
follows from a user's number is refused above the limit with a ValueError
naming the argument, and an allocation the system refuses below it is a
MemoryError. Each case runs in its own process under a 4 GiB address-space
limit, as a hostile probe would: a panic, an abort or the OOM killer fails it.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

import bsolid

PRELUDE = """
import resource, sys
resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))
import numpy as np, bsolid
from bsolid import shapes, knots
"""

# (id, code, the exception expected, a fragment of its message)
CASES = [
    ("grid-1e4-per-direction", "g = np.linspace(0, 1, 10**4); shapes.box().evaluate_grid(g, g, g)", "ValueError", "u, v, w: the result"),
    ("curve-in-R100000", "bsolid.BSplineCurve(np.zeros((2, 100000))).evaluate(np.zeros(10**7))", "ValueError", "params: the result"),
    ("mesh-plot-points-1e7", "shapes.box().mesh(plot_points=10**7)", "ValueError", "plot_points: the mesh"),
    ("sample-plot-points-1e12", "bsolid.BSplineCurve([[0.0], [1.0]]).sample(plot_points=10**12)", "ValueError", "plot_points: the sample parameters"),
    ("mesh-per-span-1e9", "shapes.torus().mesh(per_span=10**9)", "ValueError", "per_span"),
    ("helix-1e9-turns", "shapes.helix(turns=1e9)", "ValueError", "turns: the helix"),
    ("clamped-uniform-1e12", "knots.clamped_uniform(10**12, 1)", "ValueError", "n: the knot vector"),
    ("refined-box-1500-knots", "k = np.linspace(0.001, 0.999, 1500); s = shapes.box().refine(u=k, v=k, w=k); s.mesh()", "ValueError", "-direction: the new control net"),
    ("quadrature-1e6", "shapes.torus().quadrature(10**6)", "ValueError", "points_per_span: the quadrature rule would need"),
    ("quadrature-gauss-points", "shapes.torus().quadrature([5000, 1, 1])", "ValueError", "points_per_span must be at most 1024"),
    ("validity-samples-1e6", "shapes.torus().validity_report(samples=10**6)", "ValueError", "samples: the det J samples would need"),
    ("plot-points-2**70", "shapes.box().mesh(plot_points=2**70)", "ValueError", "plot_points must be an integer in"),
    ("plot-points-negative", "shapes.box().mesh(plot_points=-3)", "ValueError", "plot_points must be an integer of at least 0"),
    ("degree-above-64", "bsolid.BSplineCurve(np.zeros((70, 2)), degree=65)", "ValueError", "degree must be at most 64"),
    ("elevate-above-64", "bsolid.BSplineCurve(np.zeros((61, 2)), degree=60).elevate_degree(5)", "ValueError", "degree must be at most 64"),
    # below a raised limit the allocation fails: a MemoryError, not an abort
    ("memory-error-below-the-limit", "bsolid.set_limits(max_bytes=1 << 40); bsolid.BSplineCurve([[0.0], [1.0]]).evaluate(np.zeros(10**9))", "MemoryError", ""),
    ("memory-error-in-meshing", "shapes.torus().mesh(plot_points=300)", "MemoryError", "out of memory"),
    ("memory-error-in-sampling", "bsolid.BSplineCurve([[0.0], [1.0]]).sample(plot_points=10**9)", "MemoryError", "out of memory"),
    ("memory-error-in-a-long-refinement", "shapes.torus().refine(u=np.linspace(0.01, 0.99, 10**6))", "MemoryError", "out of memory"),
    ("memory-error-in-refinement", "bsolid.set_limits(max_bytes=1 << 40); k = np.linspace(0.001, 0.999, 1500); shapes.box().refine(u=k, v=k, w=k)", "MemoryError", "out of memory"),
]


@pytest.mark.parametrize("code, kind, fragment", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_big_requests_are_clean_errors(code, kind, fragment):
    script = PRELUDE + textwrap.dedent(f"""
    try:
        {code}
    except BaseException as e:
        print(type(e).__name__, "|", e)
        sys.exit(0)
    print("no error")
    """)
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, (r.returncode, r.stderr[-2000:])
    out = r.stdout.strip()
    assert out.startswith(kind + " |"), out
    assert fragment in out, out


def test_the_limit_can_be_raised_and_restored():
    old = bsolid.set_limits(max_bytes=1000)
    try:
        assert bsolid.limits() == {"max_bytes": 1000}
        with pytest.raises(ValueError, match=r"params: the result \(200 x 1 float64 values\) would need 1600 bytes, above the limit of 1000 bytes"):
            bsolid.BSplineCurve([[0.0], [1.0]]).evaluate(np.zeros(200))
        bsolid.BSplineCurve([[0.0], [1.0]]).evaluate(np.zeros(100))
    finally:
        bsolid.set_limits(**old)
    assert bsolid.limits() == old


def test_the_limit_from_the_environment():
    r = subprocess.run(
        [sys.executable, "-c", "import bsolid; print(bsolid.limits()['max_bytes'])"],
        capture_output=True, text=True, env={"BSOLID_MAX_BYTES": "12345", "PATH": ""}, timeout=60,
    )
    assert r.stdout.strip() == "12345", r.stderr


def test_a_long_knot_vector_is_counted_before_it_is_converted():
    """10^8 knots of the wrong length: refused on their count, without a
    Python list of 10^8 floats (8.6 GB and 31 s before)."""
    r = subprocess.run([sys.executable, "-c", PRELUDE + textwrap.dedent("""
        resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))
        k = np.zeros(10**8)
        try:
            bsolid.BSplineSolid(np.zeros((3, 3, 3, 3)), degree=2, knots=k)
        except ValueError as e:
            print(e)
        """)], capture_output=True, text=True, timeout=60)
    assert "so it needs 6 knots, got 100000000" in r.stdout, r.stderr[-2000:]
