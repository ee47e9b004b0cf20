"""bsolid.dask (issue 16, bounded memory): writing a grid to zarr holds at most
a few chunks in memory at once. A child process writes a 200^3 grid of the
torus (192 MB of float64) in 50^3 chunks (3 MB each) to zarr on dask's
threaded scheduler with 2 threads; its peak memory (VmHWM) after the write,
less its peak before the write (imports done, graph built), is what the write
held at once, and it must be a small fraction of the result. The store is
then read back here: the right shape and chunks, and a block across chunk
boundaries equal to the in-memory evaluate_grid bit for bit."""

import json
import subprocess
import sys

import numpy as np
import pytest

dask = pytest.importorskip("dask")
da = pytest.importorskip("dask.array")
zarr = pytest.importorskip("zarr")

from bsolid import shapes  # noqa: E402

N, CHUNK, DIM = 200, 50, 3
RESULT_BYTES = N**3 * DIM * 8  # 192 MB
CHUNK_BYTES = CHUNK**3 * DIM * 8  # 3 MB

CHILD = r"""
import json, sys
import numpy as np
import dask, zarr
import bsolid.dask as bd
from bsolid import shapes

def hwm():
    with open("/proc/self/status") as f:
        return [int(l.split()[1]) for l in f if l.startswith("VmHWM")][0] * 1024

n, chunk, path = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
after_imports = hwm()
s = shapes.torus()
g = np.linspace(0, 1, n)
X = bd.evaluate_grid(s, g, g ** 2, np.sqrt(g), chunks=chunk)
before = hwm()
with dask.config.set(scheduler="threads", num_workers=2):
    bd.to_zarr(X, path, compressors=None)
print(json.dumps({"after_imports": after_imports, "before": before, "after": hwm()}))
"""


def grids():
    g = np.linspace(0, 1, N)
    return g, g**2, np.sqrt(g)


def test_grid_to_zarr_holds_a_few_chunks_at_once(tmp_path, record_property):
    path = tmp_path / "grid.zarr"
    r = subprocess.run([sys.executable, "-c", CHILD, str(N), str(CHUNK), str(path)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    m = json.loads(r.stdout.strip().splitlines()[-1])
    growth = m["after"] - m["before"]
    for k, b in m.items():
        record_property(f"vmhwm_{k}_bytes", b)
    record_property("peak_growth_bytes", growth)
    print(f"\n{N}^3 grid ({RESULT_BYTES / 1e6:.0f} MB) to zarr in {CHUNK}^3 chunks ({CHUNK_BYTES / 1e6:.0f} MB), "
          f"2 threads: VmHWM {m['after_imports'] / 1e6:.1f} MB after imports, {m['before'] / 1e6:.1f} MB "
          f"with the graph built, {m['after'] / 1e6:.1f} MB after the write: the write grew the peak by "
          f"{growth / 1e6:.1f} MB = {growth / CHUNK_BYTES:.1f} chunks = {growth / RESULT_BYTES:.1%} of the result")
    assert growth < RESULT_BYTES / 3
    assert growth < 20 * CHUNK_BYTES

    z = zarr.open(str(path), mode="r")
    assert z.shape == (N, N, N, DIM) and z.dtype == np.float64
    assert z.chunks == (CHUNK, CHUNK, CHUNK, DIM)
    u, v, w = grids()
    sl = (slice(37, 113), slice(90, 160), slice(150, 200))  # across chunk boundaries, to the last point
    want = shapes.torus().evaluate_grid(u[sl[0]], v[sl[1]], w[sl[2]])
    assert z[sl].tobytes() == want.tobytes()
