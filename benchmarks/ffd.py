"""Free-form deformation (issue 14): bsolid.ffd side by side with splinepy's FFD,
in one process, on the same vertices and the same lattice.

    python benchmarks/ffd.py            # full sizes: writes the FFD section of BENCHMARKS.md
    python benchmarks/ffd.py --quick    # small sizes: the correctness checks only

Cases:

- F1: deform 1e6 vertices with an 8 x 8 x 8 cubic lattice (one control
  point moved, and a layer). splinepy's FFD is given the same lattice as a
  splinepy BSpline and the same padding; its result is checked against
  bsolid's to 1e-12 of the mesh's size before anything is timed. Times: the
  whole pipeline (lattice, embedding, move, deformation) for both; bsolid's
  deformation of the embedded vertices, and of vertices given anew
  (embedding plus evaluation); the scattered-evaluation kernel alone
  (``lattice.evaluate(params)``), which the deformation is measured against.
  bsolid's rows again on 1 thread (a child process with RAYON_NUM_THREADS=1).
- F2: embed 1e5 points in a torus lattice by inversion (``FFD(torus,
  points)``): time, and how many did not converge (none should: the points
  are inside). The core's inversion does not report its iteration count.

The section of BENCHMARKS.md between the markers ``<!-- ffd -->`` and
``<!-- /ffd -->`` is replaced (appended the first time). ``make bench``
(benchmarks/run.py) rewrites BENCHMARKS.md whole: run this script after it.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)

import bsolid  # noqa: E402
from bsolid import ffd, shapes  # noqa: E402
from run import check, machine  # noqa: E402

BEGIN, END = "<!-- ffd -->", "<!-- /ffd -->"
LOAD = (0.0, 0.0, 0.0)


def vertices(n, seed=14):
    """n vertices of a stretched, shifted unit ball (a mesh's vertex cloud)."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    r = rng.uniform(0, 1, n) ** (1 / 3)
    return d / np.linalg.norm(d, axis=1)[:, None] * r[:, None] * (2.0, 1.0, 0.7) + (5.0, -3.0, 1.0)


def splinepy_lattice(s):
    import splinepy

    cp = np.asarray(s.control_points).transpose(2, 1, 0, 3).reshape(-1, 3)  # splinepy: u fastest
    return splinepy.BSpline(degrees=list(s.degree), knot_vectors=[list(k) for k in s.knots], control_points=cp)


def bend(f):
    """The same deformation every run: one control point up, the top layer sideways."""
    return f.moved(index=(2, 3, 3), by=(0.0, 0.0, 0.4)).moved(layer=("w", -1), by=(0.3, 0.0, 0.0))


def case_deform(n, shape=8, degree=3, padding=0.05, quick=False, only_bsolid=False):
    import gustaf
    import splinepy

    V = vertices(n)
    size = float(np.max(V.max(axis=0) - V.min(axis=0)))
    g = bend(ffd.FFD.around(V, shape=shape, degree=degree, padding=padding))
    sp = splinepy_lattice(g.lattice)

    def splinepy_pipeline():
        f = splinepy.FFD(mesh=gustaf.Vertices(V), spline=sp, padding=padding * size)
        return f.mesh.vertices

    def bsolid_pipeline():
        return bend(ffd.FFD.around(V, shape=shape, degree=degree, padding=padding)).deform()

    made = splinepy.FFD(mesh=gustaf.Vertices(V), spline=sp, padding=padding * size)

    ours = g.deform()
    err = check("F1 deform", splinepy_pipeline(), ours, float(np.max(np.abs(ours))))
    check("F1 pipeline", bsolid_pipeline(), ours, float(np.max(np.abs(ours))), tol=0.0)
    W = V[::-1].copy()  # the same points anew: embedded by the deform call
    check("F1 deform anew", g.deform(W), ours[::-1], float(np.max(np.abs(ours))), tol=0.0)
    if quick:
        return [], [("F1 deform", "splinepy FFD", err)]
    params = g.params
    if only_bsolid:
        fns = {"bsolid pipeline": bsolid_pipeline, "deform embedded": lambda: g.deform(), "kernel": lambda: g.lattice.evaluate(params)}
        return interleaved(fns, rounds=9), []
    fns = {
        "bsolid pipeline": bsolid_pipeline,
        "splinepy pipeline": splinepy_pipeline,
        "splinepy deform": lambda: made.mesh,
        "deform embedded": lambda: g.deform(),
        "deform anew": lambda: g.deform(W),
        "kernel": lambda: g.lattice.evaluate(params),
        "embed": lambda: g._embed(W),
    }
    return interleaved(fns, rounds=9, slow=("splinepy pipeline", "splinepy deform"), slow_rounds=3), [("F1 deform", "splinepy FFD", err)]


def interleaved(fns, rounds, slow=(), slow_rounds=3):
    """Medians of ``rounds`` rounds, each timing every function once in turn,
    so that other work on the machine weighs on all of them alike (``slow``
    ones only in the first ``slow_rounds``)."""
    for f in fns.values():
        f()  # warm up
    times = {k: [] for k in fns}
    for r in range(rounds):
        for k, f in fns.items():
            if k in slow and r >= slow_rounds:
                continue
            a = time.perf_counter()
            f()
            times[k].append(time.perf_counter() - a)
    return {k: statistics.median(v) for k, v in times.items()}


def case_torus(n, quick=False):
    torus = shapes.torus(2.0, 1.0)
    rng = np.random.default_rng(15)
    u = rng.uniform(0, 1, (n, 3))
    P = torus.evaluate(u)
    t0 = time.perf_counter()
    f = ffd.FFD(torus, P)
    sec = time.perf_counter() - t0
    back = f.deform()
    err = float(np.max(np.abs(back - P)))
    if not err <= 1e-12 * 3.0:
        raise AssertionError(f"F2: the undeformed torus lattice moves points by {err:.3g}")
    dist = np.linalg.norm(f.reference.evaluate(f.params) - P, axis=1)
    return {"seconds": sec, "not converged": int((~f.inside).sum()), "max distance": float(dist.max()), "n": n}


def one_thread(n):
    """bsolid's rows again in a child process with RAYON_NUM_THREADS=1."""
    import json

    env = dict(os.environ, RAYON_NUM_THREADS="1")
    out = subprocess.run([sys.executable, __file__, "--bsolid-one-thread-json", "-n", str(n)], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def section(t, torus, n, commit, t1=None):
    t1 = t1 or {}
    one = lambda k: f"; 1 thread: {t1[k] * 1e3:.2f} ms" if k in t1 else ""  # noqa: E731
    r = lambda a, b: t[a] / t[b]  # noqa: E731
    lines = [
        BEGIN,
        "## Free-form deformation (issue 14)",
        "",
        f"Made by `python benchmarks/ffd.py` at commit `{commit}` on {machine()}; splinepy {_version('splinepy')}.",
        f"{n:.0e} vertices (a stretched ball's volume), an 8 x 8 x 8 cubic lattice, one control point and one layer moved;",
        "splinepy's FFD given the same lattice and padding, its vertices checked against bsolid's to 1e-12 of the",
        "mesh's size before timing. Medians of 9 rounds (splinepy: 3), each round timing every row once in turn;",
        "2 threads; ratio = time / bsolid's pipeline.",
        f"Load average when the run began: {LOAD[0]:.1f} (1 min) on {os.cpu_count()} cores: other work shared the machine, so the",
        "absolute times are high; the ratios are of runs in the same minutes.",
        "",
        "| case | implementation | time | ratio | note |",
        "|---|---|---:|---:|---|",
        f"| F1 deform {n:.0e} vertices, 8^3 cubic lattice | bsolid (lattice, embedding, move, deformation) | {t['bsolid pipeline'] * 1e3:.2f} ms | 1.00 | `bend(FFD.around(V, 8, 3)).deform()`{one('bsolid pipeline')} |",
        f"| F1 deform {n:.0e} vertices, 8^3 cubic lattice | splinepy FFD (the same) | {t['splinepy pipeline'] * 1e3:.2f} ms | {r('splinepy pipeline', 'bsolid pipeline'):.2f} | `FFD(mesh, spline, padding).mesh` |",
        f"| F1 deform {n:.0e} vertices, 8^3 cubic lattice | bsolid `deform()` of the embedded vertices | {t['deform embedded'] * 1e3:.2f} ms | {r('deform embedded', 'bsolid pipeline'):.2f} | {t['deform embedded'] / t['kernel']:.2f} x the kernel{one('deform embedded')} |",
        f"| F1 deform {n:.0e} vertices, 8^3 cubic lattice | splinepy FFD `.mesh` of the embedded vertices | {t['splinepy deform'] * 1e3:.2f} ms | {r('splinepy deform', 'bsolid pipeline'):.2f} | {t['splinepy deform'] / t['deform embedded']:.1f} x bsolid's `deform()` |",
        f"| F1 deform {n:.0e} vertices, 8^3 cubic lattice | bsolid `deform(W)`: embedding + evaluation | {t['deform anew'] * 1e3:.2f} ms | {r('deform anew', 'bsolid pipeline'):.2f} | {t['deform anew'] / t['kernel']:.2f} x the kernel; the embedding alone {t['embed'] * 1e3:.2f} ms |",
        f"| F1 deform {n:.0e} vertices, 8^3 cubic lattice | bsolid scattered-evaluation kernel `lattice.evaluate(params)` | {t['kernel'] * 1e3:.2f} ms | {r('kernel', 'bsolid pipeline'):.2f} | {t['kernel'] / n * 1e9:.1f} ns per vertex{one('kernel')} |",
        f"| F2 embed {torus['n']:.0e} points in a torus lattice by inversion | bsolid `FFD(torus, points)` | {torus['seconds'] * 1e3:.1f} ms | | {torus['not converged']} not converged; largest distance {torus['max distance']:.2g}; iterations not reported by the core |",
        "",
        "| target | measured in this run | met? |",
        "|---|---|---|",
    ]
    x = r("splinepy pipeline", "bsolid pipeline")
    lines.append(f"| deform 1e6 vertices >= 10 x faster than splinepy's FFD | {x:.1f} x ({t['bsolid pipeline'] * 1e3:.1f} ms vs {t['splinepy pipeline'] * 1e3:.1f} ms) | {'yes' if x >= 10 else f'no, short by {10 / x:.2f} x'} |")
    if "bsolid pipeline" in t1:
        x1 = t["splinepy pipeline"] / t1["bsolid pipeline"]
        lines.append(f"| the same, bsolid on 1 thread (splinepy runs on 1) | {x1:.1f} x ({t1['bsolid pipeline'] * 1e3:.1f} ms vs {t['splinepy pipeline'] * 1e3:.1f} ms) | {'yes' if x1 >= 10 else f'no, short by {10 / x1:.2f} x'} |")
    x = t["splinepy deform"] / t["deform embedded"]
    lines.append(f"| the same, the deformation of embedded vertices alone | {x:.1f} x ({t['deform embedded'] * 1e3:.1f} ms vs {t['splinepy deform'] * 1e3:.1f} ms) | {'yes' if x >= 10 else f'no, short by {10 / x:.2f} x'} |")
    y = t["deform anew"] / t["kernel"]
    lines.append(f"| embedding + evaluation <= 2 x one scattered evaluation | {y:.2f} x ({t['deform anew'] * 1e3:.1f} ms vs {t['kernel'] * 1e3:.1f} ms) | {'yes' if y <= 2 else f'no, {y / 2:.2f} x over'} |")
    lines += ["", END]
    return "\n".join(lines)


def _version(mod):
    try:
        from importlib.metadata import version

        return version(mod)
    except Exception:  # noqa: BLE001
        return "?"


def write_section(text):
    from bsolid._files import atomic_write

    path = os.path.join(ROOT, "BENCHMARKS.md")
    old = open(path).read() if os.path.exists(path) else "# Benchmarks\n"
    if BEGIN in old and END in old:
        new = old[: old.index(BEGIN)] + text + old[old.index(END) + len(END):]
    else:
        new = old.rstrip("\n") + "\n\n" + text + "\n"
    atomic_write(path, new.encode())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small sizes: the correctness checks only, BENCHMARKS.md untouched")
    ap.add_argument("-n", type=int, default=1_000_000, help="vertices of F1 (default 1e6)")
    ap.add_argument("--bsolid-one-thread-json", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.bsolid_one_thread_json:
        import json

        print(json.dumps(case_deform(args.n, only_bsolid=True)[0]))
        return 0
    if args.quick:
        _, checks = case_deform(2000, quick=True)
        torus = case_torus(500)
        for case, impl, err in checks:
            print(f"check {case} / {impl}: max difference {err:.2e}")
        print(f"F2: {torus['not converged']} of {torus['n']} not converged")
        return 0
    global LOAD
    LOAD = os.getloadavg()
    t, checks = case_deform(args.n)
    torus = case_torus(100_000)
    t1 = one_thread(args.n)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=ROOT).stdout.strip()
    text = section(t, torus, args.n, commit, t1)
    write_section(text)
    for case, impl, err in checks:
        print(f"check {case} / {impl}: max difference {err:.2e}")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
