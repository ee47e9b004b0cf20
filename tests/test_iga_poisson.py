"""The end-to-end check of refinement, quadrature and Jacobians: Poisson's
equation solved in the solid's own basis (examples/iga_poisson.py) converges
at the theoretical rates, p + 1 in L2 and p in the H1 seminorm."""

import importlib.util
import pathlib

import numpy as np
import pytest

pytest.importorskip("scipy.sparse")

_path = pathlib.Path(__file__).resolve().parent.parent / "examples" / "iga_poisson.py"
_spec = importlib.util.spec_from_file_location("iga_poisson", _path)
poisson = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(poisson)


@pytest.mark.parametrize("name, degree", [("hollow cylinder", 2), ("hollow cylinder", 3), ("paper's NURBS ring", 2)])
def test_rates_are_the_theory(name, degree):
    """The slope of the errors over levels 1 to 3 (two halvings) is within 0.3
    of p + 1 (L2) and p (H1 seminorm). Successive rates oscillate about it on
    these coarse levels (one-element-thick directions gain one function per
    new knot, not twice as many), docs/iga.md."""
    rows, _ = poisson.convergence(poisson.geometries()[name], degree, [1, 2, 3])
    l2 = np.log2(rows[0][4] / rows[-1][4]) / 2
    h1 = np.log2(rows[0][5] / rows[-1][5]) / 2
    assert abs(l2 - (degree + 1)) <= 0.3, (l2, rows)
    assert abs(h1 - degree) <= 0.3, (h1, rows)


def test_functions_of_the_space_are_reproduced():
    """A linear u lies in the isoparametric space (x = sum R_A x_A): Galerkin
    with Dirichlet values by L2 projection reproduces it to rounding (with
    enough Gauss points for the rational integrands)."""
    old = poisson.exact, poisson.source
    try:
        poisson.exact = lambda x: (x[:, 0] + 2 * x[:, 1] - x[:, 2], np.tile([1.0, 2.0, -1.0], (len(x), 1)))
        poisson.source = lambda x: 0 * x[:, 0]
        s = poisson.geometries()["hollow cylinder"]
        _, l2, h1, _ = poisson.solve(s)
        assert l2 < 1e-12 and h1 < 1e-12
        _, l2, h1, _ = poisson.solve(poisson.at_degree(s, 2), points=12)
        assert l2 < 1e-9 and h1 < 1e-9
    finally:
        poisson.exact, poisson.source = old


def test_a_folded_solid_is_refused():
    from bsolid import paper

    with pytest.raises(ValueError, match="the solid is folded"):
        poisson.solve(paper.nurbs_example())
