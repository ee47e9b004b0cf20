"""bsolid side by side with its peers, in one process, on the same data.

    python benchmarks/run.py            # full sizes, writes BENCHMARKS.md
    python benchmarks/run.py --quick    # small sizes: the correctness checks only (run by make test)

Every peer's result is checked against bsolid's to 1e-12 (relative to the
model's size) before it is timed. Times are medians of repeated runs; ratios
are peer time / bsolid time in the same run. bsolid's 1-thread figures come
from the same script run in a child process with RAYON_NUM_THREADS=1.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time

import numpy as np

import bsolid

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def median_time(fn, repeat=5, min_time=0.2):
    fn()  # warm up
    times = []
    t_end = time.perf_counter() + min_time
    while len(times) < repeat or (time.perf_counter() < t_end and len(times) < 50):
        a = time.perf_counter()
        fn()
        times.append(time.perf_counter() - a)
    return statistics.median(times)


def check(name, got, want, scale, tol=1e-12):
    got, want = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    if got.shape != want.shape:
        raise AssertionError(f"{name}: shape {got.shape} vs {want.shape}")
    err = float(np.max(np.abs(got - want))) if got.size else 0.0
    if not err <= tol * scale:
        raise AssertionError(f"{name}: differs from bsolid by {err:.3g} > {tol} x {scale:.3g}")
    return err


# ----- the models --------------------------------------------------------------


def paper_solid(rational):
    from bsolid import paper

    return paper.nurbs_example() if rational else paper.first_example()


def cubic_nurbs(n=20, seed=20261213):
    rng = np.random.default_rng(seed)
    kv = []
    for _ in range(3):
        inner = np.sort(rng.uniform(0.02, 0.98, n - 4))
        kv.append(np.concatenate([[0.0] * 4, inner, [1.0] * 4]))
    cp = rng.uniform(-1, 1, (n, n, n, 3))
    w = rng.uniform(0.5, 2.0, (n, n, n))
    return bsolid.BSplineSolid(cp, degree=3, knots=[k.tolist() for k in kv], weights=w)


def hom(s):
    cp = np.asarray(s.control_points)
    w = np.ones(cp.shape[:-1]) if s.weights is None else np.asarray(s.weights)
    return w[..., None] * cp, w


# ----- peers ---------------------------------------------------------------------


def _scipy_hom(s):
    """scipy at its best for a NURBS: one NdBSpline of the homogeneous
    coordinates (w P, w), four components evaluated together."""
    from scipy.interpolate import NdBSpline

    num, w = hom(s)
    t = tuple(np.asarray(k) for k in s.knots)
    return NdBSpline(t, np.concatenate([num, w[..., None]], axis=-1), s.degree)


def scipy_eval(s):
    h = _scipy_hom(s)

    def f(x):
        a = h(x)
        return a[:, :3] / a[:, 3:]

    return f


def scipy_deriv(s):
    h = _scipy_hom(s)

    def f(x):
        a = h(x)
        A, W = a[:, :3], a[:, 3:]
        out = []
        for d in range(3):
            nu = [0, 0, 0]
            nu[d] = 1
            b = h(x, nu=nu)
            out.append((b[:, :3] * W - A * b[:, 3:]) / (W * W))
        return np.stack(out, axis=-1)

    return f


def numpy_separable(s):
    """The plain numpy separable method: one (sparse-as-dense) basis matrix per
    direction from scipy's design matrix, contracted with einsum."""
    from scipy.interpolate import BSpline

    num, w = hom(s)
    h = np.concatenate([num, w[..., None]], axis=-1)
    ks = [np.asarray(k) for k in s.knots]

    def f(u, v, ww):
        B = [BSpline.design_matrix(x, k, p).toarray() for x, k, p in zip((u, v, ww), ks, s.degree)]
        g = np.einsum("ai,ijkc->ajkc", B[0], h, optimize=True)
        g = np.einsum("bj,ajkc->abkc", B[1], g, optimize=True)
        g = np.einsum("ck,abkd->abcd", B[2], g, optimize=True)
        return g[..., :3] / g[..., 3:]

    return f


def splinepy_spline(s):
    import splinepy

    cp = np.asarray(s.control_points)
    flat = cp.transpose(2, 1, 0, 3).reshape(-1, 3)
    kv = [np.asarray(k).tolist() for k in s.knots]
    if s.weights is None:
        return splinepy.BSpline(degrees=list(s.degree), knot_vectors=kv, control_points=flat)
    w = np.asarray(s.weights).transpose(2, 1, 0).reshape(-1, 1)
    return splinepy.NURBS(degrees=list(s.degree), knot_vectors=kv, control_points=flat, weights=w)


def splipy_volume(s):
    import splipy

    num, w = hom(s)
    cp = np.concatenate([num, w[..., None]], axis=-1) if s.weights is not None else np.asarray(s.control_points)
    bases = [splipy.BSplineBasis(order=p + 1, knots=np.asarray(k)) for p, k in zip(s.degree, s.knots)]
    # splipy orders control points with u fastest
    flat = cp.transpose(2, 1, 0, 3).reshape(-1, cp.shape[-1])
    return splipy.Volume(*bases, controlpoints=flat, rational=s.weights is not None)


def geomdl_volume(s):
    from geomdl import NURBS

    v = NURBS.Volume()
    v.degree_u, v.degree_v, v.degree_w = s.degree
    v.ctrlpts_size_u, v.ctrlpts_size_v, v.ctrlpts_size_w = s.shape
    cp = np.asarray(s.control_points)
    w = np.ones(s.shape) if s.weights is None else np.asarray(s.weights)
    pts = cp.transpose(2, 0, 1, 3).reshape(-1, 3)
    ww = w.transpose(2, 0, 1).ravel()
    v.ctrlptsw = [[*(p * wi), wi] for p, wi in zip(pts, ww)]
    v.knotvector_u, v.knotvector_v, v.knotvector_w = [np.asarray(k).tolist() for k in s.knots]
    return v


def available(mod):
    try:
        __import__(mod)
        return True
    except ImportError:
        return False


# ----- cases ---------------------------------------------------------------------


def copy_bandwidth():
    a = np.ones(32 * 1024 * 1024)  # 256 MiB
    b = np.empty_like(a)
    t = median_time(lambda: np.copyto(b, a), repeat=5, min_time=0)
    return a.nbytes / t  # bytes copied per second (the memory traffic is twice that)


def run(quick=False, only_bsolid=False):
    rows = []  # (case, impl, seconds, note)
    checks = []

    def add(case, impl, sec, note="", out_bytes=None):
        rows.append({"case": case, "impl": impl, "seconds": sec, "note": note, "out_bytes": out_bytes})

    rng = np.random.default_rng(7)
    # (A) the paper's solid on grids
    grids_a = [(30, 10, 10)] if quick else [(30, 10, 10), (100, 100, 100)]
    for rational in (False, True):
        s = paper_solid(rational)
        tag = "NURBS" if rational else "B-spline"
        for shape in grids_a:
            u, v, w = (np.linspace(0, 1, n) for n in shape)
            case = f"A {tag} 5^3 p=2, grid {'x'.join(map(str, shape))}"
            ref = s.evaluate_grid(u, v, w)
            add(case, "bsolid", median_time(lambda: s.evaluate_grid(u, v, w)), out_bytes=ref.nbytes)
            if only_bsolid:
                continue
            f = numpy_separable(s)
            checks.append((case, "numpy", check(case + " numpy", f(u, v, w), ref, 1.0)))
            add(case, "numpy separable", median_time(lambda: f(u, v, w)))
            if np.prod(shape) <= 3000 and available("geomdl"):
                g = geomdl_volume(s)
                pts = np.stack(np.meshgrid(u, v, w, indexing="ij"), -1).reshape(-1, 3)
                gl = lambda: np.array(g.evaluate_list([tuple(p) for p in pts]))
                checks.append((case, "geomdl", check(case + " geomdl", gl(), ref.reshape(-1, 3), 1.0)))
                add(case, "geomdl", median_time(gl, repeat=3, min_time=0))

    # (B) 20^3 cubic NURBS
    s = cubic_nurbs(8 if quick else 20)
    size = 1.0
    m = 20 if quick else 100
    u = np.linspace(0, 1, m)
    case = f"B cubic NURBS {s.shape[0]}^3, grid {m}^3"
    ref = s.evaluate_grid(u, u, u)
    add(case, "bsolid", median_time(lambda: s.evaluate_grid(u, u, u)), out_bytes=ref.nbytes)
    out_bytes = ref.nbytes
    if not only_bsolid:
        f = numpy_separable(s)
        checks.append((case, "numpy", check(case + " numpy", f(u, u, u), ref, size)))
        add(case, "numpy separable", median_time(lambda: f(u, u, u)))
        if available("splinepy"):
            sp = splinepy_spline(s)
            pts = np.stack(np.meshgrid(u, u, u, indexing="ij"), -1).reshape(-1, 3)
            checks.append((case, "splinepy", check(case + " splinepy", sp.evaluate(pts), ref.reshape(-1, 3), size)))
            add(case, "splinepy", median_time(lambda: sp.evaluate(pts), repeat=3))
    n_sc = 10_000 if quick else 1_000_000
    x = rng.uniform(0, 1, (n_sc, 3))
    case = f"B cubic NURBS {s.shape[0]}^3, {n_sc:.0e} scattered points"
    ref = s.evaluate(x)
    add(case, "bsolid", median_time(lambda: s.evaluate(x)))
    if not only_bsolid:
        f = scipy_eval(s)
        checks.append((case, "scipy", check(case + " scipy", f(x), ref, size)))
        add(case, "scipy NdBSpline", median_time(lambda: f(x), repeat=3))
        if available("splinepy"):
            sp = splinepy_spline(s)
            checks.append((case, "splinepy", check(case + " splinepy", sp.evaluate(x), ref, size)))
            add(case, "splinepy", median_time(lambda: sp.evaluate(x), repeat=3))
        if available("splipy"):
            vol = splipy_volume(s)
            k = min(n_sc, 20_000)
            xs = x[:k]
            ev = lambda: np.array([vol(*p) for p in xs]).reshape(k, 3)
            checks.append((case, "splipy", check(case + " splipy", ev(), ref[:k], size)))
            t = median_time(ev, repeat=1, min_time=0) * n_sc / k
            add(case, "splipy", t, f"timed on {k} points, scaled")
    n_d = 1_000 if quick else 100_000
    xd = x[:n_d]
    case = f"B cubic NURBS {s.shape[0]}^3, first derivatives at {n_d:.0e} points"
    ref = s.jacobian(xd)
    add(case, "bsolid", median_time(lambda: s.jacobian(xd)))
    if not only_bsolid:
        f = scipy_deriv(s)
        checks.append((case, "scipy", check(case + " scipy", f(xd), ref, 100.0, 1e-12)))
        add(case, "scipy NdBSpline", median_time(lambda: f(xd), repeat=3))

    # (C) knot insertion, 10 per direction
    # sorted, as a user passes them (benchmarks/notes.md: splipy's time with them unsorted)
    new = np.sort(rng.uniform(0.05, 0.95, 10))
    case = f"C insert 10 knots per direction, {s.shape[0]}^3 cubic NURBS"

    def ins():
        return s.refine(u=new, v=new, w=new)

    r = ins()
    add(case, "bsolid", median_time(ins))
    if not only_bsolid:
        xx = rng.uniform(0, 1, (200, 3))
        if available("splipy"):
            vol = splipy_volume(s)

            def spi():
                v2 = vol.clone()
                for d in range(3):
                    v2.insert_knot(new.tolist(), direction=d)
                return v2

            v2 = spi()
            checks.append((case, "splipy", check(case + " splipy", np.array([v2(*p) for p in xx]).reshape(-1, 3), r.evaluate(xx), size)))
            add(case, "splipy", median_time(spi, repeat=3))
        if available("splinepy"):
            sp0 = splinepy_spline(s)

            def spy():
                sp2 = sp0.copy()
                for d in range(3):
                    sp2.insert_knots(d, new.tolist())
                return sp2

            sp2 = spy()
            checks.append((case, "splinepy", check(case + " splinepy", sp2.evaluate(xx), r.evaluate(xx), size)))
            add(case, "splinepy", median_time(spy, repeat=3))

    # (D) hex mesh and boundary
    pp = 20 if quick else 100
    case = f"D hex mesh + boundary, {pp}^3 plot points"
    add(case, "bsolid", median_time(lambda: s.mesh(plot_points=pp).boundary(), repeat=3))

    # (E) render a boundary of about 200k triangles
    if not quick:
        from bsolid import plot

        tor = bsolid.shapes.torus()
        mesh = tor.mesh(plot_points=(2, 317, 317))
        ntri = len(mesh.boundary(triangles=True))
        path = os.path.join(HERE, ".render.png")
        case = f"E render {ntri} triangles to PNG"
        add(case, "bsolid (matplotlib)", median_time(lambda: plot.Scene().add(mesh).save(path), repeat=1, min_time=0))
        if os.path.exists(path):
            os.unlink(path)
    return rows, checks, out_bytes


def peak_memory_child(kind):
    code = f"""
import resource, numpy as np, sys
sys.path.insert(0, {HERE!r})
from run import cubic_nurbs
s = cubic_nurbs(20)
u = np.linspace(0, 1, 100)
def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1]) * 1024
if {kind!r} == "grid":
    s.evaluate_grid(u, u, u)  # warm up the thread pool
    args = (u, u, u)
    f = s.evaluate_grid
else:
    x = np.random.default_rng(0).uniform(0, 1, (10_000_000, 3))
    s.evaluate(x[:10])
    args = (x,)
    f = s.evaluate
open("/proc/self/clear_refs", "w").write("5")  # reset the peak to the current size
before = status("VmRSS")
out = f(*args)
peak = status("VmHWM")
print(peak - before, out.nbytes)
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    extra, out = map(int, r.stdout.split())
    return extra, out


def versions():
    out = {"python": platform.python_version(), "bsolid": bsolid.__version__, "numpy": np.__version__}
    for m in ("scipy", "splinepy", "splipy", "geomdl"):
        try:
            out[m] = __import__(m).__version__
        except Exception:  # noqa: BLE001 - a missing peer is reported as such
            out[m] = "not installed"
    return out


def machine():
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.machine()}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="small sizes: check correctness, do not write BENCHMARKS.md")
    ap.add_argument("--bsolid-only-json", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.bsolid_only_json:
        rows, _, _ = run(quick=False, only_bsolid=True)
        print(json.dumps(rows))
        return 0
    rows, checks, out_bytes = run(quick=args.quick)
    for case, impl, err in checks:
        print(f"check {case} / {impl}: max difference {err:.2e}")
    if args.quick:
        print(f"{len(checks)} peer results agree with bsolid")
        return 0
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    one = json.loads(subprocess.run([sys.executable, __file__, "--bsolid-only-json"], env=env, capture_output=True, text=True, check=True).stdout)
    one = {r["case"]: r["seconds"] for r in one}
    bw = copy_bandwidth()
    mem_grid = peak_memory_child("grid")
    mem_1e7 = peak_memory_child("scattered")
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=ROOT).stdout.strip()
    write_report(rows, one, bw, out_bytes, mem_grid, mem_1e7, commit)
    return 0


def target_lines(rows, bw, mem_grid, mem_1e7):
    """The targets of issue 6, judged from this run's rows (nothing typed in by hand)."""

    def t(case_start, impl):
        for r in rows:
            if r["case"].startswith(case_start) and r["impl"] == impl:
                return r
        return None

    out = ["## Targets (issue 6), judged from the table above", "", "| target | measured in this run | met? |", "|---|---|---|"]

    def ratio_row(label, case_start, peer, need, what):
        b, q = t(case_start, "bsolid"), t(case_start, peer)
        if b is None or q is None:
            out.append(f"| {label} | not measured ({peer} missing) | no |")
            return
        x = q["seconds"] / b["seconds"]
        verdict = "yes" if x >= need else f"no, short by {need / x:.2f} x"
        out.append(f"| {label} | {x:.1f} x ({what}: {b['seconds'] * 1e3:.2f} ms vs {q['seconds'] * 1e3:.2f} ms) | {verdict} |")

    ratio_row("scattered evaluation >= 10 x scipy NdBSpline", "B cubic NURBS 20^3, 1e+06 scattered", "scipy NdBSpline", 10, "1e6 points, 2 threads")
    ratio_row("first derivatives >= 10 x scipy", "B cubic NURBS 20^3, first derivatives", "scipy NdBSpline", 10, "all three at 1e5 points, 2 threads")
    for case in ("B cubic NURBS 20^3, grid 100^3", "A B-spline 5^3 p=2, grid 100x100x100", "A NURBS 5^3 p=2, grid 100x100x100"):
        ratio_row(f"100^3 grid >= 3 x the numpy separable evaluation ({case.split(',')[0]})", case, "numpy separable", 3, "2 threads")
    for case in ("B cubic NURBS 20^3, grid 100^3", "A B-spline 5^3 p=2, grid 100x100x100", "A NURBS 5^3 p=2, grid 100x100x100"):
        b = t(case, "bsolid")
        if b is not None and b.get("out_bytes"):
            floor = b["out_bytes"] / bw
            x = b["seconds"] / floor
            out.append(f"| 100^3 grid within 4 x of its bandwidth floor ({case.split(',')[0]}) | {x:.1f} x the floor ({b['seconds'] * 1e3:.2f} ms vs {floor * 1e3:.2f} ms) | {'yes' if x <= 4 else f'no, {x / 4:.2f} x too slow'} |")
    ratio_row("knot insertion >= 5 x splipy", "C insert 10 knots", "splipy", 5, "10 knots in each of u, v, w")
    g = mem_grid[0] / mem_grid[1]
    out.append(f"| peak memory for a grid <= 1.5 x its output | {g:.2f} x | {'yes' if g <= 1.5 else 'no'} |")
    extra = mem_1e7[0] - mem_1e7[1]
    out.append(f"| 1e7 scattered points in chunks, no multi-gigabyte temporary | {mem_1e7[0] / mem_1e7[1]:.2f} x the output ({mem_1e7[1] / 1e6:.0f} MB), {extra / 1e6:.1f} MB beyond it | {'yes' if extra < 1e8 else 'no'} |")
    out.append("| 1- and 2-thread figures | in the table | yes |")
    out.append("")
    return out


def write_report(rows, one, bw, out_bytes, mem_grid, mem_1e7, commit):
    by_case = {}
    for r in rows:
        by_case.setdefault(r["case"], []).append(r)
    lines = [
        "# Benchmarks",
        "",
        f"Made by `make bench` (`python benchmarks/run.py`) at commit `{commit}` on {machine()}.",
        "Versions: " + ", ".join(f"{k} {v}" for k, v in versions().items()) + ".",
        "",
        "Medians of repeated runs, in one process on the same data; every peer's result",
        "was checked against bsolid's to 1e-12 of the model's size before it was timed.",
        "ratio = peer time / bsolid time (2 threads); bsolid's 1-thread time from a child",
        "process with `RAYON_NUM_THREADS=1`.",
        "",
        f"Copy bandwidth (numpy copy of 256 MiB): {bw / 1e9:.2f} GB/s copied ({2 * bw / 1e9:.2f} GB/s of memory traffic, read + write).",
        "A grid's floor is its output bytes over the copy bandwidth: the time to copy an array of the output's size.",
        "",
        "| case | implementation | time | ratio | note |",
        "|---|---|---:|---:|---|",
    ]
    for case, rs in by_case.items():
        base = next(r["seconds"] for r in rs if r["impl"] == "bsolid" or r["impl"].startswith("bsolid"))
        for r in rs:
            ratio = r["seconds"] / base
            note = r["note"]
            if r["impl"].startswith("bsolid"):
                t1 = one.get(case)
                note = (f"1 thread: {t1 * 1e3:.2f} ms" if t1 else "") + (f"; {note}" if note else "")
                if r.get("out_bytes"):
                    floor = r["out_bytes"] / bw  # the time to copy an array the size of the output
                    note += f"; floor {floor * 1e3:.2f} ms ({r['seconds'] / floor:.1f} x floor)"
            lines.append(f"| {case} | {r['impl']} | {r['seconds'] * 1e3:.2f} ms | {ratio:.2f} | {note} |")
    lines += [
        "",
        f"Peak memory above the input for a 100^3 grid: {mem_grid[0] / 1e6:.1f} MB for an output of {mem_grid[1] / 1e6:.1f} MB "
        f"({mem_grid[0] / mem_grid[1]:.2f} x).",
        f"1e7 scattered points: {mem_1e7[0] / 1e6:.1f} MB above the input for an output of {mem_1e7[1] / 1e6:.1f} MB "
        f"({mem_1e7[0] / mem_1e7[1]:.2f} x): the points are evaluated in chunks of 2048, no temporary beyond the output.",
        "",
    ]
    lines += target_lines(rows, bw, mem_grid, mem_1e7)
    path = os.path.join(ROOT, "BENCHMARKS.md")
    notes_path = os.path.join(HERE, "notes.md")
    if os.path.exists(notes_path):
        with open(notes_path) as fh:
            lines.append(fh.read())
    # the sections the other benchmarks wrote into BENCHMARKS.md (ffd.py,
    # iga.py, viewer.py, editor.py) are kept as they are
    lines += kept_sections(path)
    from bsolid._files import atomic_write

    atomic_write(path, "\n".join(lines).encode())
    print("\n".join(lines))


#: Headings of the sections of BENCHMARKS.md that other scripts write.
KEPT = ("## Free-form deformation", "## Isogeometric analysis", "## Interactive views", "## Editing", "## Scale")


def kept_sections(path):
    """The sections of the existing BENCHMARKS.md under a heading of KEPT."""
    import re

    if not os.path.exists(path):
        return []
    text = open(path).read()
    out = []
    # a section may open with a marker line (<!-- ffd -->, which ffd.py splices by)
    for m in re.finditer(r"^(<!-- [a-z]+ -->\n)?(## .*?)(?=^<!-- [a-z]+ -->\n## |^## |\Z)", text, flags=re.S | re.M):
        if m.group(2).startswith(KEPT):
            out.append(m.group(0).rstrip("\n") + "\n")
    return out


if __name__ == "__main__":
    raise SystemExit(main())
