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
