"""Scale (docs/scale.md): an N^3 grid of the 20^3 cubic NURBS solid of
benchmarks/run.py written to zarr with bsolid.dask, against the in-memory
kernel's rate and the disk's write rate measured in the same run; peak
memory of each job measured in a child process (VmHWM); also the same grid
with ``out=`` into a memmapped .npy file, and to zarr on a LocalCluster of 2
worker processes (the peak is the larger worker's).

    .venv/bin/python benchmarks/scale.py [N] [CHUNK] [DIR]
    .venv/bin/python benchmarks/scale.py voxels [N] [CHUNK] [DIR]

The second form voxelises the default torus on an N^3 grid (``bsolid.dask.voxelize``,
zarr with its default codec), with its time and peak memory, and against it
the general inversion of every centre, timed on a sample of the centres.
"""

import json
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))

CHILD = r"""
import json, os, sys, time, resource
import numpy as np
sys.path.insert(0, {here!r})
import run as R
s = R.cubic_nurbs(20)


def peak():
    # this process's peak resident memory (VmHWM) in bytes
    with open("/proc/self/status") as f:
        return [int(l.split()[1]) for l in f if l.startswith("VmHWM")][0] * 1024


n, chunk, path, job = {n}, {chunk}, {path!r}, {job!r}
g = np.linspace(0, 1, n)
t0 = time.perf_counter()
if job == "memory":
    x = s.evaluate_grid(g[:chunk], g, g)          # one slab in memory: the kernel's rate
    pts = x.shape[0] * x.shape[1] * x.shape[2]
elif job == "disk":
    a = np.ones((chunk, n, n, 3))                  # the same bytes as one slab, written and synced
    with open(path, "wb") as f:
        for _ in range(max(1, n // chunk)):
            a.tofile(f)
        f.flush(); os.fsync(f.fileno())
    pts = max(1, n // chunk) * chunk * n * n
elif job == "memmap":
    out = np.lib.format.open_memmap(path, mode="w+", dtype=np.float64, shape=(n, n, n, 3))
    s.evaluate_grid(g, g, g, out=out)             # slab by slab into the file's pages
    out.flush()
    pts = n ** 3
elif job == "distributed":
    import dask, zarr, distributed
    import bsolid.dask as bd
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        t0 = time.perf_counter()
        X = bd.evaluate_grid(s, g, g, g, chunks=chunk)
        bd.to_zarr(X, path, overwrite=True, compressors=None)
        pts = n ** 3
        dt_job = time.perf_counter() - t0
        workers = client.run(peak)
    client_hwm = peak()
    hwm_job = max(workers.values())
elif job == "voxels":
    import dask, zarr
    import bsolid.dask as bd
    from bsolid import shapes
    t = shapes.torus()
    vox = bd.voxelize(t, shape=n, chunks=chunk)
    with dask.config.set(scheduler="threads", num_workers=2):
        bd.to_zarr(vox.occupancy, path, overwrite=True)
    pts = n ** 3
    dt_job, hwm_job = time.perf_counter() - t0, peak()
    import dask.array as da
    inside = float(da.from_zarr(path).mean().compute())   # after the peak is read: chunk by chunk
elif job == "invert":
    from bsolid import shapes
    import bsolid.dask as bd
    t = shapes.torus()
    vox = bd.voxelize(t, shape=n, chunks=chunk)
    rng = np.random.default_rng(0)
    k = 20000
    idx = rng.integers(0, n, size=(k, 3))
    c = vox.origin + idx * vox.pitch
    t0 = time.perf_counter()
    t.invert(c)
    pts = k
else:
    import dask, zarr
    import bsolid.dask as bd
    X = bd.evaluate_grid(s, g, g, g, chunks=chunk)
    with dask.config.set(scheduler="threads", num_workers=2):
        bd.to_zarr(X, path, overwrite=True, compressors=None)   # uncompressed: float grids compress poorly
    pts = n ** 3
dt, hwm = time.perf_counter() - t0, peak()
if job in ("voxels", "distributed"):
    dt, hwm = dt_job, hwm_job
extra = {{"inside": inside}} if job == "voxels" else {{"client_peak_bytes": client_hwm}} if job == "distributed" else {{}}
print(json.dumps({{"job": job, "points": pts, "seconds": dt, "rate": pts / dt, "peak_bytes": hwm, **extra}}))
"""


def child(n, chunk, path, job):
    code = CHILD.format(here=HERE, n=n, chunk=chunk, path=path, job=job)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def voxels(argv):
    n = int(argv[2]) if len(argv) > 2 else 400
    chunk = int(argv[3]) if len(argv) > 3 else 100
    where = argv[4] if len(argv) > 4 else tempfile.mkdtemp(prefix="bsolid-voxels-")
    v = child(n, chunk, os.path.join(where, "voxels.zarr"), "voxels")
    i = child(n, chunk, "", "invert")
    print(f"torus voxelised on a {n}^3 grid ({n ** 3 / 1e6:.1f} M voxels), chunks {chunk}^3, 2 threads, to zarr")
    print(f"  voxelize: {v['seconds']:7.2f} s, {v['rate'] / 1e6:6.2f} M voxels/s, peak {v['peak_bytes'] / 1e6:6.1f} MB, "
          f"{100 * v['inside']:.1f} % inside")
    every = n ** 3 / i["rate"]
    print(f"  the general inversion of every centre: {i['rate'] / 1e3:.1f} k points/s (on {i['points']} random centres), "
          f"so {every:.0f} s for the grid: {every / v['seconds']:.0f} x the time")


def main(argv):
    if len(argv) > 1 and argv[1] == "voxels":
        return voxels(argv)
    n = int(argv[1]) if len(argv) > 1 else 400
    chunk = int(argv[2]) if len(argv) > 2 else 100
    where = argv[3] if len(argv) > 3 else tempfile.mkdtemp(prefix="bsolid-scale-")
    res = {job: child(n, chunk, os.path.join(where, f"{job}.out"), job)
           for job in ("memory", "disk", "zarr", "memmap", "distributed")}
    out_bytes = n ** 3 * 3 * 8
    print(f"{n}^3 grid ({out_bytes / 1e9:.2f} GB of float64), chunks {chunk}^3, 2 threads")
    for job, r in res.items():
        who = " (per worker; the client's {:.1f} MB)".format(r["client_peak_bytes"] / 1e6) if job == "distributed" else ""
        print(f"  {job:11s}: {r['rate'] / 1e6:8.1f} M points/s, {r['seconds']:7.2f} s, peak {r['peak_bytes'] / 1e6:8.1f} MB{who}")
    slower = min(res["memory"]["rate"], res["disk"]["rate"])
    print(f"  zarr at {slower / res['zarr']['rate']:.2f} x the time of the slower of the kernel and the disk")


if __name__ == "__main__":
    main(sys.argv)
