"""Smoke test of an installed bsolid wheel: run by `make wheel` (scripts/wheel_check.sh)
in a fresh virtual environment that has only the wheel and its dependencies.

    python scripts/wheel_smoke.py

Checks that bsolid is imported from that environment (not a source tree), that
the paper's solids evaluate to the README's values and to the paper's own
formula (bsolid.paper.explicit_sum), and that every dispatched kernel (scattered
values and Jacobians, grids, derivative grids, knot insertion) gives the same
results to rounding in a child process with BSOLID_SIMD=baseline, which forces
the kernels' baseline copies (no AVX2, no FMA) on any CPU.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile

import numpy as np

import bsolid
from bsolid import paper

# README, "In Python": the NURBS variant of the paper's first example (In[38])
README_POINT = [0.1, 0.5, 0.9]
README_VALUE = [-0.74773609, 0.59609848, 0.47205151]
README_DU = [2.11671735, 1.05930862, 0.68868023]


def cubic_nurbs(n=12, seed=20261215):
    rng = np.random.default_rng(seed)
    knots = []
    for _ in range(3):
        inner = np.sort(rng.uniform(0.02, 0.98, n - 4))
        knots.append(np.concatenate([[0.0] * 4, inner, [1.0] * 4]).tolist())
    cp = rng.uniform(-1, 1, (n, n, n, 3))
    w = rng.uniform(0.5, 2.0, (n, n, n))
    return bsolid.BSplineSolid(cp, degree=3, knots=knots, weights=w)


def results() -> dict[str, np.ndarray]:
    """Everything the dispatched kernels compute, on fixed data."""
    rng = np.random.default_rng(7)
    pts = rng.uniform(0, 1, (5000, 3))
    g = np.linspace(0, 1, 17)
    out = {}
    for name, s in [
        ("first", paper.first_example()),
        ("nurbs", paper.nurbs_example()),
        ("cubic", cubic_nurbs()),
    ]:
        out[f"{name} values"] = s.evaluate(pts)
        out[f"{name} jacobians"] = s.jacobian(pts)
        out[f"{name} grid"] = s.evaluate_grid(g, g, g)
        out[f"{name} grid d/dv"] = s.evaluate_grid(g, g, g, deriv=(0, 1, 0))
        r = s.refine(u=[0.3, 0.61]).insert_knot(w=0.45)
        out[f"{name} refined"] = r.evaluate(pts[:500])
    out["readme"] = paper.nurbs_example().evaluate([README_POINT])
    out["readme d/du"] = paper.nurbs_example().derivative([README_POINT], deriv=(1, 0, 0))
    return out


def main() -> int:
    if len(sys.argv) == 3 and sys.argv[1] == "--save":
        np.savez(sys.argv[2], **results())
        return 0
    where = os.path.dirname(os.path.abspath(bsolid.__file__))
    if not where.startswith(os.path.abspath(sys.prefix)):
        print(f"bsolid imported from {where}, not from this environment ({sys.prefix})")
        return 1
    print(f"bsolid {bsolid.__version__} from {where}")
    r = results()
    np.testing.assert_allclose(r["readme"][0], README_VALUE, rtol=0, atol=5e-9)
    np.testing.assert_allclose(r["readme d/du"][0], README_DU, rtol=0, atol=5e-9)
    print(f"README: solid.evaluate([{README_POINT}]) = {r['readme'][0]}")
    rng = np.random.default_rng(11)
    pts = rng.uniform(0, 1, (2000, 3))
    for s in (paper.first_example(), paper.nurbs_example()):
        err = np.max(np.abs(s.evaluate(pts) - paper.explicit_sum(s, pts)))
        assert err <= 1e-13, f"differs from the paper's formula by {err:.3g}"
    print("the paper's solids equal the paper's formula to 1e-13 at 2000 points")

    # the same work on the baseline copies of the kernels, in a child process
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "baseline.npz")
        env = dict(os.environ, BSOLID_SIMD="baseline")
        subprocess.run([sys.executable, __file__, "--save", path], env=env, check=True)
        with np.load(path) as f:
            base = {k: f[k] for k in f.files}
    differ = 0
    for k, v in r.items():
        scale = max(1.0, float(np.max(np.abs(v))))
        err = float(np.max(np.abs(v - base[k])))
        assert err <= 1e-13 * scale, f"{k}: the two copies differ by {err:.3g}"
        differ += int(np.count_nonzero(v != base[k]))
    total = sum(v.size for v in r.values())
    print(
        f"default and BSOLID_SIMD=baseline agree to 1e-13 on {len(r)} results "
        f"({total} values, {differ} of them not bit-identical: "
        + ("FMA rounding, so the AVX2+FMA copy ran by default)" if differ else "the same copy ran)")
    )
    import bsolid.viewer

    page = bsolid.viewer.to_html(bsolid.shapes.torus())  # the front-end's bundle ships in the wheel
    print(f"the viewer's bundle is in the wheel ({len(bsolid.viewer.bundle())} bytes); a torus's page is {len(page)} bytes")
    print("smoke test passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
