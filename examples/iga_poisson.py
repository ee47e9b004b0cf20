"""Isogeometric analysis with bsolid: -Δu = f on a NURBS solid, in the solid's own basis.

Galerkin with the spline's basis (Hughes, Cottrell & Bazilevs 2005): the
stiffness matrix and load vector assembled per Bézier element (``bsolid.iga``:
extraction for the IEN array, the element Gauss rules, the basis and its
derivatives at their points) into ``scipy.sparse``; Dirichlet values by L2
projection onto the boundary's basis; a manufactured solution
``u = sin(x / 2) cos(2 y / 5) exp(3 z / 10)`` (``f = -Δu = 0.32 u``); h-refinement by
knot insertion (every span halved) for degrees 2 and 3. The L2 error should
fall at the rate p + 1 and the H1 seminorm error at the rate p
(docs/iga.md shows the table; tests/test_iga_poisson.py asserts the rates on
the coarse levels).

Run ``python examples/iga_poisson.py [LEVELS] [--plot OUT.png]``.
"""

from __future__ import annotations

import sys

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from bsolid import iga, paper, shapes


#: Frequencies of the manufactured solution: low enough that the coarse
#: levels are already in the asymptotic range.
A, B, C = 0.5, 0.4, 0.3


def exact(x):
    """The manufactured solution ``u = sin(a x) cos(b y) exp(c z)`` and its
    gradient at points x (N, 3)."""
    s, c, e = np.sin(A * x[:, 0]), np.cos(B * x[:, 1]), np.exp(C * x[:, 2])
    u = s * c * e
    grad = np.stack([A * np.cos(A * x[:, 0]) * c * e, -B * s * np.sin(B * x[:, 1]) * e, C * u], -1)
    return u, grad


def source(x):
    """f = -Δu = (a^2 + b^2 - c^2) u."""
    return (A * A + B * B - C * C) * exact(x)[0]


def geometries():
    """The two solids of the example: the exact hollow cylinder, and the
    paper's NURBS ring (Fig. 7, step 3: In[23]'s ring with circle weights).
    The paper's In[38] NURBS solid is folded (``validity_report`` says so):
    no Galerkin method applies on it."""
    return {
        "hollow cylinder": shapes.cylinder(2.0, inner_radius=1.0),
        "paper's NURBS ring": paper.hollow_cylinder_step(3),
    }


def at_degree(s, p):
    """``s`` with degree p in every direction (exact elevation)."""
    up = {d: p - q for d, q in zip("uvw", s.degree) if q < p}
    return s.elevate_degree(**up) if up else s


def refined(s, level):
    """``s`` with every non-empty knot span halved ``level`` times (knot insertion)."""
    for _ in range(level):
        kw = {}
        for d, knots in zip("uvw", s.knots):
            lo, hi = s.domain["uvw".index(d)]
            k = np.unique(np.asarray(knots))
            k = k[(k >= lo) & (k <= hi)]
            kw[d] = (k[:-1] + k[1:]) / 2
        s = s.refine(**kw)
    return s


def _physical_gradients(s, params, dvals):
    """grad R = J^{-T} dR/d(u, v, w), from the basis derivatives (N, 3, nb)."""
    jac = s.jacobian(params)  # (N, 3, 3): J[i, j] = dx_i / du_j
    return np.matmul(np.transpose(np.linalg.inv(jac), (0, 2, 1)), dvals)


def _boundary_dofs(s):
    """Per face of the parametric box that is not a closed seam: the face
    (a surface) and the solid's flat control-point index of each of its
    control points. A clamped face's net is the solid's layer."""
    shape = s.shape
    index = np.arange(np.prod(shape)).reshape(shape)
    faces = []
    for f, face in enumerate(s.boundary()):
        d, end = divmod(f, 2)
        if s.closed[d]:
            continue
        layer = np.take(index, -1 if end else 0, axis=d)
        assert face.shape == layer.shape, "a clamped face's net is the solid's layer"
        faces.append((face, layer.ravel()))
    return faces


#: Elements per chunk of the assembly (the basis at a chunk's Gauss points is
#: a few tens of MB).
CHUNK = 256


def _chunks(n):
    return [slice(a, min(a + CHUNK, n)) for a in range(0, n, CHUNK)]


def solve(s, points=None):
    """Solve the Poisson problem on solid ``s`` in its own basis, with
    ``points`` Gauss points per direction and element (default p + 1).

    Returns ``(ndofs, l2_error, h1_seminorm_error, coefficients)``.
    """
    rep = s.validity_report()
    if rep.status == "folded":
        raise ValueError(f"the solid is folded ({len(rep.folded)} cells): no Galerkin method applies on it")
    p = max(s.degree)
    ext = iga.extract(s)
    rule = iga.element_quadrature(s, points or p + 1)
    nel, nqe, _ = rule.params.shape
    nb = ext.ien.shape[1]
    n = int(np.prod(s.shape))
    ke = np.empty((nel, nb, nb))
    fe = np.empty((nel, nb))
    for c in _chunks(nel):
        params = rule.params[c].reshape(-1, 3)
        idx, val = s.basis_functions(params, deriv=1)
        m = c.stop - c.start
        # the IEN of the extraction is the support of every element's points
        assert (idx.reshape(m, nqe, nb) == ext.ien[c, None, :]).all()
        grad = _physical_gradients(s, params, val[:, 1:, :]).reshape(m, nqe, 3, nb)
        w = rule.weights[c]
        # K_e = sum_q w_q G_q^T G_q, one batched product per chunk
        g = (grad * np.sqrt(w)[:, :, None, None]).reshape(m, nqe * 3, nb)
        ke[c] = np.matmul(np.transpose(g, (0, 2, 1)), g)
        rhs = (w * source(rule.points[c].reshape(-1, 3)).reshape(m, nqe))
        fe[c] = np.einsum("eq,eqa->ea", rhs, val[:, 0, :].reshape(m, nqe, nb))
    rows = np.repeat(ext.ien, nb, axis=1).ravel()
    cols = np.tile(ext.ien, (1, nb)).ravel()
    k = sp.csr_matrix((ke.ravel(), (rows, cols)), shape=(n, n))
    f = np.bincount(ext.ien.ravel(), weights=fe.ravel(), minlength=n)
    # Dirichlet values: the L2 projection of the exact solution onto the
    # boundary's basis, all faces at once (they share edges)
    mb_rows, mb_cols, mb_data, gb = [], [], [], np.zeros(n)
    faces = _boundary_dofs(s)
    for face, dofs in faces:
        fr = iga.element_quadrature(face, p + 2)
        fi, fv = face.basis_functions(fr.params.reshape(-1, 2))
        g = dofs[fi]
        wq = fr.weights.ravel()
        mb_rows.append(np.repeat(g, fi.shape[1], axis=1).ravel())
        mb_cols.append(np.tile(g, (1, fi.shape[1])).ravel())
        mb_data.append((wq[:, None, None] * fv[:, :, None] * fv[:, None, :]).ravel())
        gb += np.bincount(g.ravel(), weights=(wq[:, None] * fv * exact(fr.points.reshape(-1, 3))[0][:, None]).ravel(), minlength=n)
    mb = sp.csr_matrix((np.concatenate(mb_data), (np.concatenate(mb_rows), np.concatenate(mb_cols))), shape=(n, n))
    bnd = np.unique(np.concatenate([d for _, d in faces]))
    inner = np.setdiff1d(np.arange(n), bnd)
    coef = np.zeros(n)
    coef[bnd] = spla.spsolve(mb[bnd][:, bnd].tocsc(), gb[bnd])
    rhs = f[inner] - k[inner][:, bnd] @ coef[bnd]
    coef[inner] = spla.spsolve(k[inner][:, inner].tocsc(), rhs)
    # the errors, with one more point per direction
    er = iga.element_quadrature(s, p + 2)
    l2 = h1 = 0.0
    for c in _chunks(er.params.shape[0]):
        ep = er.params[c].reshape(-1, 3)
        ei, ev = s.basis_functions(ep, deriv=1)
        uh = np.einsum("na,na->n", ev[:, 0], coef[ei])
        gh = np.einsum("nia,na->ni", _physical_gradients(s, ep, ev[:, 1:, :]), coef[ei])
        u, gu = exact(er.points[c].reshape(-1, 3))
        wq = er.weights[c].ravel()
        l2 += np.sum(wq * (uh - u) ** 2)
        h1 += np.sum(wq * np.sum((gh - gu) ** 2, axis=-1))
    return n, np.sqrt(l2), np.sqrt(h1), coef


def convergence(geometry, degree, levels):
    """Rows ``(level, elements, dofs, h, L2 error, H1 error)`` of a study, and
    the observed rates between successive levels."""
    base = at_degree(geometry, degree)
    rows = []
    for lev in levels:
        s = refined(base, lev)
        n, l2, h1, _ = solve(s)
        rows.append((lev, iga.extract(s).elements, n, 2.0**-lev, l2, h1))
    rates = [(np.log2(a[4] / b[4]), np.log2(a[5] / b[5])) for a, b in zip(rows, rows[1:])]
    return rows, rates


def main(argv=None):
    args = list(sys.argv[1:] if argv is None else argv)
    plot = None
    if "--plot" in args:
        i = args.index("--plot")
        plot = args[i + 1]
        del args[i : i + 2]
    levels = range(int(args[0]) if args else 4)
    results = {}
    for name, geometry in geometries().items():
        for p in (2, 3):
            rows, rates = convergence(geometry, p, levels)
            results[name, p] = rows
            print(f"\n{name}, degree {p}")
            print("| level | elements | dofs | L2 error | rate | H1 error | rate |")
            print("|---|---|---|---|---|---|---|")
            for k, (lev, ne, n, _h, l2, h1) in enumerate(rows):
                r = rates[k - 1] if k else (None, None)
                fmt = lambda x: "" if x is None else f"{x:.2f}"
                print(f"| {lev} | {ne} | {n} | {l2:.3e} | {fmt(r[0])} | {h1:.3e} | {fmt(r[1])} |")
    if plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), constrained_layout=True)
        for (name, p), rows in results.items():
            h = np.array([r[3] for r in rows])
            for ax, col, label in ((axes[0], 4, "L2"), (axes[1], 5, "H1 seminorm")):
                e = np.array([r[col] for r in rows])
                ax.loglog(h, e, "o-", label=f"{name}, p = {p}")
                ax.set_title(f"{label} error")
        for ax, shift in ((axes[0], 1), (axes[1], 0)):
            for p in (2, 3):
                h = 2.0 ** -np.array(list(levels), dtype=float)
                ax.loglog(h, 0.5 * h ** (p + shift) * results["hollow cylinder", p][0][4 + (1 - shift)] / h[0] ** (p + shift),
                          "k:", lw=0.8)
            ax.set_xlabel("h / h0 (dotted: slopes p + 1 in L2, p in H1)")
            hs = 2.0 ** -np.array(list(levels), dtype=float)
            ax.set_xticks(hs, [f"1/{2 ** k}" if k else "1" for k in levels])
            ax.minorticks_off()
            ax.invert_xaxis()
        axes[0].legend(fontsize=7)
        from bsolid._files import save_figure

        save_figure(fig, plot)
        print(f"wrote {plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
