"""Isogeometric analysis: Bézier extraction and the assembly of the stiffness
matrix of a 20^3-element cubic solid (8000 elements), bsolid against the same
assembly written with scipy's BSpline design matrices, in one process on the
same solid and Gauss rule.

    python benchmarks/iga.py            # full size, writes its section of BENCHMARKS.md
    python benchmarks/iga.py --quick    # 4^3 elements: the correctness check only

Both assemblies compute K_AB = sum_q w_q grad R_A . grad R_B per element and
sum them into a scipy.sparse matrix; they differ in how the basis functions,
their derivatives and the Jacobians at the Gauss points are found (bsolid's
``basis_functions`` and ``jacobian``; scipy's ``BSpline.design_matrix`` per
direction, tensor products and the Jacobian from the control net). The two
matrices are checked equal (1e-12 relative) before timing. Times are medians.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import time

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import BSpline

import bsolid
from bsolid import iga

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
P = 3


def solid(elements):
    """A cubic B-spline solid of elements^3 knot spans: a box with a wavy net."""
    n = elements + P
    g = np.linspace(0, 1, n)
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    pts = np.stack([x + 0.05 * np.sin(3 * y), y + 0.05 * np.sin(3 * z), z + 0.05 * np.sin(3 * x)], -1)
    knots = np.concatenate([np.zeros(P), np.linspace(0, 1, elements + 1), np.ones(P)])
    return bsolid.BSplineSolid(pts, degree=P, knots=knots)


def _assemble(ien, w, grad, n):
    """K from per-element gradients grad (nel, nq, 3, nb) and weights (nel, nq)."""
    nel, nq, _, nb = grad.shape
    g = (grad * np.sqrt(w)[:, :, None, None]).reshape(nel, nq * 3, nb)
    return _sparse(ien, np.matmul(np.transpose(g, (0, 2, 1)), g), n)


#: Elements per chunk of bsolid's assembly: the basis at a chunk's Gauss
#: points stays in cache-sized memory (all 8000 elements at once need 1 GB).
CHUNK = 128


def bsolid_assembly(s, ext, nq):
    rule = iga.element_quadrature(s, nq)
    nel, nqe, _ = rule.params.shape
    nb = ext.ien.shape[1]
    ke = np.empty((nel, nb, nb))
    for a in range(0, nel, CHUNK):
        c = slice(a, min(a + CHUNK, nel))
        params = rule.params[c].reshape(-1, 3)
        _, val = s.basis_functions(params, deriv=1)
        jac = s.jacobian(params)
        grad = np.matmul(np.transpose(np.linalg.inv(jac), (0, 2, 1)), val[:, 1:, :])
        g = (grad.reshape(-1, nqe, 3, nb) * np.sqrt(rule.weights[c])[:, :, None, None]).reshape(-1, nqe * 3, nb)
        ke[c] = np.matmul(np.transpose(g, (0, 2, 1)), g)
    return _sparse(ext.ien, ke, int(np.prod(s.shape)))


def _sparse(ien, ke, n):
    nb = ien.shape[1]
    rows = np.repeat(ien, nb, axis=1).ravel()
    cols = np.tile(ien, (1, nb)).ravel()
    return sp.csr_matrix((ke.ravel(), (rows, cols)), shape=(n, n))


def _design(t, x):
    """Per 1-D point the P + 1 non-zero values and first derivatives of the
    basis and the index of the first, from scipy's design matrices: N from
    degree P, N' from degree P - 1 by N'_i = P (M_{i-1} / (t_{i+P} - t_i) -
    M_i / (t_{i+P+1} - t_{i+1})), M the degree P - 1 basis on t[1:-1]."""
    n = len(t) - P - 1
    b = BSpline.design_matrix(x, t, P).toarray()
    m = BSpline.design_matrix(x, t[1:-1], P - 1).toarray()  # M_j = N_{j+1, P-1}, j = 0..n-2
    d = np.zeros_like(b)
    for i in range(n):
        if i >= 1 and t[i + P] > t[i]:
            d[:, i] += P * m[:, i - 1] / (t[i + P] - t[i])
        if i <= n - 2 and t[i + P + 1] > t[i + 1]:
            d[:, i] -= P * m[:, i] / (t[i + P + 1] - t[i + 1])
    first = np.clip(np.searchsorted(t, x, side="right") - 1, P, n - 1) - P
    rows = np.arange(len(x))[:, None]
    cols = first[:, None] + np.arange(P + 1)
    return b[rows, cols], d[rows, cols], first


def scipy_assembly(s, ext, nq):
    """The same K with the basis from scipy's design matrices."""
    gx, gw = np.polynomial.legendre.leggauss(nq)
    gx, gw = (gx + 1) / 2, gw / 2
    pts = np.asarray(s.control_points)
    per = []
    for d in range(3):
        t = np.asarray(s.knots[d])
        k = np.unique(t)
        a, b = k[:-1], k[1:]
        x = (a[:, None] + (b - a)[:, None] * gx).ravel()
        per.append((x, (b - a)[:, None] * gw, *_design(t, x), len(a)))
    ne = [p[5] for p in per]
    nel = int(np.prod(ne))
    e = np.arange(nel)
    eu, ev, ew = np.unravel_index(e, ne)
    q = np.arange(nq)
    # 1-D values per element and Gauss point: (nel, nq, P + 1)
    def take(d, idx, arr):
        return arr[(idx[:, None] * nq + q)]
    nu, du = take(0, eu, per[0][2]), take(0, eu, per[0][3])
    nv, dv = take(1, ev, per[1][2]), take(1, ev, per[1][3])
    nw, dw = take(2, ew, per[2][2]), take(2, ew, per[2][3])
    # tensor products at the nq^3 points of each element, local C order
    def tp(a, b, c):
        return np.einsum("eia,ejb,ekc->eijkabc", a, b, c).reshape(nel, nq**3, (P + 1) ** 3)
    dr = np.stack([tp(du, nv, nw), tp(nu, dv, nw), tp(nu, nv, dw)], 2)  # (nel, nq^3, 3, nb)
    # the element's control points, in the IEN's order
    cp = pts.reshape(-1, 3)[ext.ien]  # (nel, nb, 3)
    jac = np.einsum("eqja,eai->eqij", dr, cp)  # J[i, j] = dx_i / du_j
    inv = np.linalg.inv(jac)
    grad = np.einsum("eqji,eqja->eqia", inv, dr)
    wq = np.einsum("ei,ej,ek->eijk", per[0][1][eu], per[1][1][ev], per[2][1][ew]).reshape(nel, nq**3)
    w = wq * np.abs(np.linalg.det(jac))
    return _assemble(ext.ien, w, grad, int(np.prod(s.shape)))


def median_time(fn, repeat):
    fn()
    times = []
    for _ in range(repeat):
        a = time.perf_counter()
        fn()
        times.append(time.perf_counter() - a)
    return statistics.median(times)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    elements = 4 if args.quick else 20
    s = solid(elements)
    nq = P + 1
    ext = iga.extract(s)
    k1 = bsolid_assembly(s, ext, nq)
    k2 = scipy_assembly(s, ext, nq)
    err = abs(k1 - k2).max() / abs(k1).max()
    assert err <= 1e-12, f"the assemblies differ by {err:.3g} relative"
    if args.quick:
        print(f"iga benchmark: {ext.elements} elements, the two stiffness matrices agree to {err:.1e}")
        return 0
    rep = 5
    t_ext = median_time(lambda: iga.extract(s), rep)
    t_b = median_time(lambda: bsolid_assembly(s, ext, nq), rep)
    t_s = median_time(lambda: scipy_assembly(s, ext, nq), rep)
    title = f"cubic B-spline solid, {elements}^3 = {ext.elements} elements, {nq}^3 Gauss points each, {k1.shape[0]} functions"
    rows = [
        "## Isogeometric analysis (issue 15)",
        "",
        f"`python benchmarks/iga.py`, one run on {os.cpu_count()} cores: {title}. The two stiffness matrices agree to {err:.1e} (relative).",
        "",
        "| step | implementation | time | ratio |",
        "|---|---|---|---|",
        f"| Bézier extraction (operators, IEN, Bézier points) | bsolid `iga.extract` | {t_ext * 1e3:.1f} ms | {t_ext / t_b:.2f} of bsolid's assembly |",
        f"| stiffness assembly (basis, Jacobians, element matrices, scipy.sparse) | bsolid (`element_quadrature`, `basis_functions`, `jacobian`) | {t_b * 1e3:.1f} ms | 1.00 |",
        f"| stiffness assembly, the same | scipy `BSpline.design_matrix` per direction, tensor products in numpy | {t_s * 1e3:.1f} ms | {t_s / t_b:.2f} |",
        "",
    ]
    text = "\n".join(rows)
    print(text)
    path = os.path.join(ROOT, "BENCHMARKS.md")
    old = open(path, encoding="utf-8").read()
    pattern = re.compile(r"## Isogeometric analysis \(issue 15\)\n.*?(?=\n## |\Z)", re.S)
    new = pattern.sub(text.rstrip("\n"), old) if pattern.search(old) else old.rstrip("\n") + "\n\n" + text
    with open(path, "w", encoding="utf-8") as f:
        f.write(new)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
