"""bsolid.dask (issue 16): chunked results equal the in-memory ones bit for
bit, for regular and irregular chunks, on the threaded scheduler and on a
LocalCluster of 2 worker processes; errors are the in-memory ValueErrors;
bad chunks and zarr paths are refused before any work."""

import pickle

import numpy as np
import pytest

dask = pytest.importorskip("dask")
da = pytest.importorskip("dask.array")

import bsolid  # noqa: E402
import bsolid.dask as bd  # noqa: E402
from bsolid import paper, shapes  # noqa: E402

SOLIDS = {"torus": shapes.torus, "nurbs": paper.nurbs_example, "refined": lambda: shapes.sphere().refine(u=[0.3], w=[0.1, 0.7])}
CHUNKS = [(7, 5, 9), 4, ((3, 10, 4), (1, 16), (17,))]


@pytest.mark.parametrize("chunks", CHUNKS, ids=["regular", "one-int", "irregular"])
@pytest.mark.parametrize("name", SOLIDS)
def test_grid_equals_the_in_memory_grid_bit_for_bit(name, chunks):
    s = SOLIDS[name]()
    u, v, w = np.linspace(0, 1, 17), np.linspace(0, 1, 17) ** 2, np.sqrt(np.linspace(0, 1, 17))
    with dask.config.set(scheduler="threads"):
        X = bd.evaluate_grid(s, u, v, w, chunks=chunks)
        assert X.shape == (17, 17, 17, 3)
        assert X.compute().tobytes() == s.evaluate_grid(u, v, w).tobytes()
        D = bd.evaluate_grid(s, u, v, w, chunks=chunks, deriv=(1, 0, 1))
        assert D.compute().tobytes() == s.evaluate_grid(u, v, w, deriv=(1, 0, 1)).tobytes()
        J = bd.jacobian_determinant_grid(s, u, v, w, chunks=chunks)
        U, V, W = np.meshgrid(u, v, w, indexing="ij")
        ref = s.jacobian_determinant(np.stack([U, V, W], axis=-1))
        assert J.compute().tobytes() == ref.tobytes()


def test_curves_and_surfaces_too():
    c = paper.curve_3d()
    t = np.linspace(0, 1, 50)
    assert bd.evaluate_grid(c, t, chunks=7).compute().tobytes() == c.evaluate_grid(t).tobytes()
    surf = paper.random_surface(seed=0)
    assert bd.evaluate_grid(surf, t, t[:20], chunks=(9, 20)).compute().tobytes() == surf.evaluate_grid(t, t[:20]).tobytes()


def test_scattered_points_from_a_chunked_array():
    s = shapes.torus()
    x = np.random.default_rng(0).uniform(size=(1000, 3))
    for P in (da.from_array(x, chunks=(137, 3)), x):
        Y = bd.evaluate(s, P, chunks=250 if P is x else None)
        assert Y.shape == (1000, 3)
        assert Y.compute(scheduler="threads").tobytes() == s.evaluate(x).tobytes()


def test_errors_are_the_in_memory_errors():
    s = shapes.torus()
    u = np.linspace(0, 1, 10)
    bad = np.r_[u, 1.5]
    with pytest.raises(ValueError) as want:
        s.evaluate_grid(u, bad, u)
    with pytest.raises(ValueError) as got:
        bd.evaluate_grid(s, u, bad, u, chunks=4)  # before any work: the graph is not even built
    assert str(got.value) == str(want.value)
    x = np.random.default_rng(1).uniform(size=(300, 3))
    x[211, 1] = 2.0
    with pytest.raises(ValueError) as want:
        s.evaluate(x)
    with pytest.raises(ValueError) as got:
        bd.evaluate(s, da.from_array(x, chunks=(50, 3))).compute(scheduler="threads")
    assert type(got.value) is ValueError
    assert str(got.value) == str(want.value) == "v = 2 at params[211, 1] is outside the v-direction domain [0, 1]"


def _same_error(in_memory, chunked):
    """The chunked call raises exactly ValueError (not a subclass, not a
    wrapper) with the in-memory call's message."""
    with pytest.raises(ValueError) as want:
        in_memory()
    with pytest.raises(ValueError) as got:
        chunked()
    assert type(want.value) is ValueError and type(got.value) is ValueError
    assert str(got.value) == str(want.value)
    return str(got.value)


def test_errors_are_exactly_the_in_memory_valueerrors():
    s = shapes.torus()
    x = np.random.default_rng(4).uniform(size=(300, 3))
    out = x.copy()
    out[257, 2] = -0.5
    nan = x.copy()
    nan[123, 0] = np.nan
    with dask.config.set(scheduler="threads"):
        for P, row in ((out, "params[257, 2]"), (nan, "params[123, 0]")):
            msg = _same_error(lambda: s.evaluate(P), lambda: bd.evaluate(s, da.from_array(P, chunks=(40, 3))).compute())
            assert row in msg
            assert _same_error(lambda: s.evaluate(P), lambda: bd.evaluate(s, P, chunks=(100, 7, 193)).compute()) == msg
    assert "NaN" in _same_error(lambda: s.evaluate(nan), lambda: bd.evaluate(s, nan, chunks=64).compute())
    # a curve's (N,) parameters: the row in the whole array too
    c = paper.curve_3d()
    t = np.linspace(0, 1, 60)
    t[47] = 1.25
    assert "params[47]" in _same_error(lambda: c.evaluate(t), lambda: bd.evaluate(c, t, chunks=8).compute())
    # a grid parameter of jacobian_determinant_grid: refused before the graph
    # is built, the in-memory grid's error
    u = np.linspace(0, 1, 12)
    for bad in (np.r_[u, 1.5], np.r_[u[:5], np.nan, u[5:]]):
        for args in ((bad, u, u), (u, bad, u), (u, u, bad)):
            _same_error(lambda: s.evaluate_grid(*args), lambda: bd.jacobian_determinant_grid(s, *args, chunks=5))


@pytest.mark.parametrize("chunks, match", [
    (0, r"chunks\[0\] must be a positive integer"),
    ((4, -1, 4), r"chunks\[1\] must be a positive integer"),
    ((4, 4), r"chunks must be a positive integer or one per axis \(3\)"),
    ((4, 4, 2.5), r"chunks\[2\] must be a positive integer"),
    (((3, 3), 4, 4), r"chunks\[0\] must sum to the axis length 10, got \(3, 3\)"),
    (True, r"chunks must be a positive integer or one per axis"),
])
def test_bad_chunks_are_refused(chunks, match):
    u = np.linspace(0, 1, 10)
    with pytest.raises(ValueError, match=match):
        bd.evaluate_grid(shapes.torus(), u, u, u, chunks=chunks)
    with pytest.raises(ValueError, match=match):
        bd.jacobian_determinant_grid(shapes.torus(), u, u, u, chunks=chunks)


ROWS = r"chunks must be a positive integer \(rows per block\) or a tuple of positive row sizes summing to the number of rows 100, got "
COLUMNS = r"; chunks counts rows only \(the 3 columns are always one block\), so for dask's \(rows, columns\) pass the rows alone: chunks="


@pytest.mark.parametrize("chunks, match", [
    (0, ROWS + "0$"),
    (-1, ROWS + "-1$"),
    (2.5, ROWS + r"2\.5$"),
    (True, ROWS + "True$"),
    ("auto", ROWS + "'auto'$"),
    ((), ROWS + r"\(\)$"),
    ((50, 0, 50), ROWS + r"\(50, 0, 50\)$"),
    ((50, 2.5, 47.5), ROWS + r"\(50, 2\.5, 47\.5\)$"),
    ((50, True, 49), ROWS + r"\(50, True, 49\)$"),
    ((30, 30, 30), r"chunks must sum to the number of rows 100, got \(30, 30, 30\) \(sum 90\)$"),
    ((60, 50), r"chunks must sum to the number of rows 100, got \(60, 50\) \(sum 110\)$"),
    ((25, 3), r"chunks must sum to the number of rows 100, got \(25, 3\) \(sum 28\)" + COLUMNS + "25$"),
    (((25,), (3,)), ROWS + r"\(\(25,\), \(3,\)\)" + COLUMNS + r"\(25,\)$"),
])
def test_bad_row_chunks_of_evaluate_are_refused(chunks, match, monkeypatch):
    s = shapes.torus()
    x = np.random.default_rng(5).uniform(size=(100, 3))

    def no_work(*args, **kwargs):
        raise AssertionError("a block ran")

    monkeypatch.setattr(bd, "_points_block", no_work)
    for P in (x, da.from_array(x, chunks=(30, 3))):
        with pytest.raises(ValueError, match=match):
            bd.evaluate(s, P, chunks=chunks)


def test_row_chunks_of_evaluate():
    s = shapes.torus()
    x = np.random.default_rng(6).uniform(size=(100, 3))
    ref = s.evaluate(x).tobytes()
    for chunks, rows in ((7, (7,) * 14 + (2,)), (np.int64(50), (50, 50)), ((1, 98, 1), (1, 98, 1)), ([97, 3], (97, 3)), (None, None)):
        for P in (x, da.from_array(x, chunks=(30, 2))):
            Y = bd.evaluate(s, P, chunks=chunks)
            assert Y.chunks == ((rows or (P.chunks[0] if isinstance(P, da.Array) else (100,))), (3,))
            assert Y.compute(scheduler="threads").tobytes() == ref


def test_a_curve_takes_its_parameters_as_in_memory():
    c = paper.curve_3d()
    t = np.random.default_rng(7).uniform(size=90)
    ref = c.evaluate(t)
    assert ref.shape == (90, 3)
    for P, chunks in ((t, 11), (t, (45, 45)), (da.from_array(t, chunks=13), None), (t[:, None], 20), (da.from_array(t[:, None], chunks=(8, 1)), None)):
        Y = bd.evaluate(c, P, chunks=chunks)
        assert Y.shape == (90, 3)
        assert Y.compute(scheduler="threads").tobytes() == ref.tobytes()
    with pytest.raises(ValueError, match=r"params must have shape \(N, 1\) or \(N,\) for a BSplineCurve, got shape \(90, 2\)"):
        bd.evaluate(c, np.zeros((90, 2)))


def test_zarr_round_trip_and_existing_paths(tmp_path):
    zarr = pytest.importorskip("zarr")
    s = paper.nurbs_example()
    g = np.linspace(0, 1, 21)
    X = bd.evaluate_grid(s, g, g, g, chunks=8)
    path = tmp_path / "grid.zarr"
    bd.to_zarr(X, path)
    assert np.asarray(zarr.open(str(path), mode="r")).tobytes() == s.evaluate_grid(g, g, g).tobytes()
    with pytest.raises(ValueError, match=r"grid\.zarr' exists; pass overwrite=True to replace it"):
        bd.to_zarr(X, path)
    bd.to_zarr(X * 2, path, overwrite=True, attrs={"what": "twice"})
    assert np.array_equal(np.asarray(zarr.open(str(path), mode="r")), 2 * s.evaluate_grid(g, g, g))
    assert zarr.open(str(path), mode="r").attrs["what"] == "twice"
    # a write that fails part way leaves the old store whole and no temporary
    bad = bd.evaluate(s, da.from_array(np.array([[0.5, 0.5, 0.5]] * 40 + [[2.0, 0.5, 0.5]]), chunks=8))
    with pytest.raises(ValueError, match="params"):
        bd.to_zarr(bad, path, overwrite=True)
    assert np.array_equal(np.asarray(zarr.open(str(path), mode="r")), 2 * s.evaluate_grid(g, g, g))
    with pytest.raises(ValueError, match="params"):
        bd.to_zarr(bad, tmp_path / "new.zarr")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["grid.zarr"]


def _bits(a):
    a = np.asarray(a)
    return a.dtype, a.shape, a.tobytes()


def test_the_spline_pickles_compactly_and_exactly():
    s = shapes.torus().refine(u=[0.4])
    data = pickle.dumps(s)
    back = pickle.loads(data)
    x = np.random.default_rng(2).uniform(size=(200, 3))
    assert back.evaluate(x).tobytes() == s.evaluate(x).tobytes()
    net_bytes = np.asarray(s.control_points).nbytes + np.asarray(s.weights).nbytes
    assert len(data) < 3 * net_bytes + 4096


@pytest.mark.parametrize("make", [shapes.torus, lambda: shapes.torus().refine(u=[0.4], w=[0.3]), paper.curve_3d,
                                  lambda: paper.random_surface(seed=0)], ids=["torus", "refined-torus", "curve", "surface"])
def test_the_pickled_spline_has_the_same_bits(make):
    s = make()
    back = pickle.loads(pickle.dumps(s))
    assert type(back) is type(s)
    assert back.degree == s.degree and back.closed == s.closed and back.rational == s.rational
    knots = [s.knots] if isinstance(s, bsolid.BSplineCurve) else list(s.knots)
    back_knots = [back.knots] if isinstance(s, bsolid.BSplineCurve) else list(back.knots)
    assert len(knots) == len(back_knots) == s._NDIR
    for a, b in zip(knots, back_knots):
        assert _bits(a) == _bits(b)
    assert _bits(back.control_points) == _bits(s.control_points)
    if s.rational:
        assert _bits(back.weights) == _bits(s.weights)
    else:
        assert back.weights is None and s.weights is None
    nd = s._NDIR
    x = np.random.default_rng(8).uniform(size=(100, nd))
    assert back.evaluate(x).tobytes() == s.evaluate(x).tobytes()


def test_voxelize_marks_the_inside():
    t = shapes.torus()  # radius 2, tube 1, about z
    vox = bd.voxelize(t, shape=(24, 24, 8), chunks=(12, 8, 8))
    occ = vox.occupancy.compute(scheduler="threads")
    assert occ.shape == (24, 24, 8) and occ.dtype == bool
    i, j, k = np.meshgrid(np.arange(24), np.arange(24), np.arange(8), indexing="ij")
    c = vox.origin + np.stack([i, j, k], axis=-1) * vox.pitch
    rho = np.hypot(np.hypot(c[..., 0], c[..., 1]) - 2.0, c[..., 2])
    clear = np.abs(rho - 1.0) > 1e-9  # centres not on the surface
    assert np.array_equal(occ[clear], (rho < 1.0)[clear])
    assert 0 < occ.sum() < occ.size
    with pytest.raises(ValueError, match="exactly one of pitch= or shape="):
        bd.voxelize(t, chunks=4)
    with pytest.raises(ValueError, match="pitch must be positive and finite"):
        bd.voxelize(t, pitch=0.0, chunks=4)


def test_a_local_cluster_of_two_processes_gives_the_same_bits(tmp_path):
    distributed = pytest.importorskip("distributed")
    s = paper.nurbs_example()
    g = np.linspace(0, 1, 19)
    x = np.random.default_rng(3).uniform(size=(500, 3))
    bad = x.copy()
    bad[377, 0] = -1.0
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        X = bd.evaluate_grid(s, g, g, g, chunks=(5, 19, 7))
        assert client.compute(X).result().tobytes() == s.evaluate_grid(g, g, g).tobytes()
        Y = bd.evaluate(s, da.from_array(x, chunks=(128, 3)))
        assert client.compute(Y).result().tobytes() == s.evaluate(x).tobytes()
        assert client.compute(bd.evaluate(s, x, chunks=(100, 1, 399))).result().tobytes() == s.evaluate(x).tobytes()
        # irregular chunks, a derivative, det J, a zarr store written by the workers
        chunks = ((3, 11, 5), (19,), (1, 9, 9))
        Xi = bd.evaluate_grid(s, g, g ** 2, g, chunks=chunks)
        assert Xi.chunks[:3] == chunks
        assert client.compute(Xi).result().tobytes() == s.evaluate_grid(g, g ** 2, g).tobytes()
        D = bd.evaluate_grid(s, g, g ** 2, g, chunks=chunks, deriv=(1, 0, 1))
        assert client.compute(D).result().tobytes() == s.evaluate_grid(g, g ** 2, g, deriv=(1, 0, 1)).tobytes()
        J = bd.jacobian_determinant_grid(s, g, g ** 2, g, chunks=chunks)
        U, V, W = np.meshgrid(g, g ** 2, g, indexing="ij")
        assert client.compute(J).result().tobytes() == s.jacobian_determinant(np.stack([U, V, W], axis=-1)).tobytes()
        zarr = pytest.importorskip("zarr")
        path = tmp_path / "cluster.zarr"
        bd.to_zarr(bd.evaluate_grid(s, g, g, g, chunks=(5, 19, 7)), path)
        assert np.asarray(zarr.open(str(path), mode="r")).tobytes() == s.evaluate_grid(g, g, g).tobytes()
        # voxels, irregular chunks: the same bits as on threads and in one block
        vox = bd.voxelize(shapes.torus(), shape=(20, 20, 8), chunks=((7, 13), (20,), (3, 5)))
        whole = bd.voxelize(shapes.torus(), shape=(20, 20, 8), chunks=(20, 20, 8))
        assert client.compute(vox.occupancy).result().tobytes() == whole.occupancy.compute(scheduler="threads").tobytes()
        # a block's error: exactly the in-memory ValueError, not a worker's wrapper
        nan = x.copy()
        nan[401, 2] = np.nan
        for P in (bad, nan):
            with pytest.raises(ValueError) as want:
                s.evaluate(P)
            with pytest.raises(ValueError) as got:
                client.compute(bd.evaluate(s, da.from_array(P, chunks=(128, 3)))).result()
            assert type(got.value) is ValueError
            assert str(got.value) == str(want.value)


class _Counting:
    """Stands in for a spline's core object and counts the calls into it."""

    def __init__(self, core):
        self._core, self.calls = core, []

    def __getattr__(self, name):
        value = getattr(self._core, name)
        if callable(value):
            def call(*a, **k):
                self.calls.append(name)
                return value(*a, **k)
            return call
        return value


@pytest.mark.parametrize("job", ["grid", "deriv", "det", "points", "voxels"])
def test_each_block_calls_the_core_once(job):
    s = shapes.torus()
    g = np.linspace(0, 1, 12)
    x = np.random.default_rng(5).uniform(size=(90, 3))
    if job == "grid":
        X, blocks = bd.evaluate_grid(s, g, g, g, chunks=(5, 12, 7)), 3 * 2
    elif job == "deriv":
        X, blocks = bd.evaluate_grid(s, g, g, g, chunks=(5, 12, 7), deriv=(0, 1, 0)), 3 * 2
    elif job == "det":
        X, blocks = bd.jacobian_determinant_grid(s, g, g, g, chunks=(12, 4, 12)), 3
    elif job == "points":
        X, blocks = bd.evaluate(s, x, chunks=20), 5
    else:
        X = bd.voxelize(s, shape=(12, 12, 6), chunks=(6, 12, 3)).occupancy
        blocks = 4
    counting = []
    if job == "voxels":
        real = bd._occupancy

        def occupancy(*a):
            c = _Counting(real(*a))
            counting.append(c)
            return c
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(bd, "_occupancy", occupancy)
            X.compute(scheduler="sync")
        calls = [n for c in counting for n in c.calls]
    else:
        c = _Counting(s._s)
        object.__setattr__(s, "_s", c)
        try:
            X.compute(scheduler="sync")
        finally:
            object.__setattr__(s, "_s", c._core)
        calls = [n for n in c.calls if n not in ("ndir", "dim")]
    assert len(calls) == blocks, calls
    assert len(set(calls)) == 1, calls  # one entry point of the core, once per block
