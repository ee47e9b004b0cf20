"""Voxelising (issue 16): ``bsolid.dask.voxelize`` marks a voxel inside exactly
when the general inversion of its centre converges, with the regions away
from the boundary taking one test (the core's ``voxel`` module), for the
exact shapes, the paper's solids (folded ones among them) and random solids,
for any chunking; bad input is refused before any work."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("dask")

import bsolid  # noqa: E402
import bsolid.dask as bd  # noqa: E402
from bsolid import _core, paper, shapes  # noqa: E402

SOLIDS = {
    "torus": shapes.torus,
    "hollow torus, open": lambda: shapes.torus(inner_tube_radius=0.5, angle=4.0),
    "sphere": shapes.sphere,
    "hollow sphere": lambda: shapes.sphere(inner_radius=0.5),
    "cylinder": shapes.cylinder,
    "hollow cylinder": lambda: shapes.cylinder(inner_radius=1.0),
    "helix": shapes.helix,
    "first example (folds)": paper.first_example,
    "NURBS example (folds)": paper.nurbs_example,
    "ring": paper.ring_solid,
}


def centres(vox):
    n = vox.occupancy.shape
    idx = np.stack(np.meshgrid(*[np.arange(k) for k in n], indexing="ij"), axis=-1)
    return vox.origin + idx * vox.pitch


@pytest.mark.parametrize("name", SOLIDS)
def test_inside_exactly_when_the_inversion_converges(name):
    s = SOLIDS[name]()
    vox = bd.voxelize(s, shape=(22, 19, 17), chunks=((5, 17), (19,), (8, 9)))
    got = vox.occupancy.compute(scheduler="threads")
    want = s.invert(centres(vox).reshape(-1, 3)).converged.reshape(got.shape)
    assert got.dtype == bool and np.array_equal(got, want)
    assert 0 < got.sum() < got.size


def wavy(seed, degree, n=5, amp=0.08):
    rng = np.random.default_rng(seed)
    g = np.stack(np.meshgrid(*[np.linspace(0, 1, n)] * 3, indexing="ij"), axis=-1)
    w = rng.uniform(0.5, 2.0, size=(n, n, n)) if seed % 2 else None
    return bsolid.BSplineSolid(g + amp * rng.standard_normal(g.shape), degree=degree, weights=w)


@settings(max_examples=16, deadline=None)
@given(seed=st.integers(0, 2**31), degree=st.integers(1, 3), n=st.integers(9, 14), amp=st.sampled_from([0.03, 0.1]))
def test_random_solids_agree_with_the_inversion(seed, degree, n, amp):
    s = wavy(seed, degree, amp=amp)
    vox = bd.voxelize(s, shape=n, chunks=5)
    got = vox.occupancy.compute(scheduler="threads")
    want = s.invert(centres(vox).reshape(-1, 3)).converged.reshape(got.shape)
    if s.validity_report().status == "folded":
        # several preimages: Newton in every sub-cell that may hold the
        # centre can find one (a parameter within tol: inside by the same
        # rule) that the inversion's closest-point search misses
        assert not (want & ~got).any()
    else:
        assert np.array_equal(got, want)


def test_any_chunking_gives_the_same_bits():
    t = shapes.torus()
    runs = [bd.voxelize(t, shape=(40, 33, 14), chunks=c).occupancy.compute(scheduler="threads")
            for c in [(40, 33, 14), 7, ((1, 39), (16, 17), (5, 4, 5))]]
    assert all(r.tobytes() == runs[0].tobytes() for r in runs)
    # pitch= is the same grid as the shape it gives
    vox = bd.voxelize(t, pitch=6.0 / 40, chunks=20)
    assert vox.occupancy.shape == (40, 40, 14)


def test_only_centres_near_the_boundary_are_tested_one_by_one():
    # a 100^3 grid of the torus: about half the voxels inside, but the centres
    # tested one by one are a thin shell, and none needs the general inversion
    t = shapes.torus()
    vox = bd.voxelize(t, shape=100, chunks=100)
    occ = bd._occupancy(t, vox.pitch, None)
    cells, patches, regions = occ.summary
    assert regions and cells > 30000 and patches > 1000
    got, (tested, inverted, nregions) = occ.classify(list(vox.origin), [0, 0, 0], [100, 100, 100])
    assert np.array_equal(got, vox.occupancy.compute(scheduler="threads"))
    assert 0.4 < got.mean() < 0.7
    assert tested < 0.15 * got.size and inverted == 0 and nregions > 1000
    # a folded solid: no regions, every centre in a box tested
    cells, patches, regions = bd._occupancy(paper.nurbs_example(), vox.pitch, None).summary
    assert not regions


def test_a_voxel_on_no_box_is_outside_and_offsets_are_global():
    t = shapes.torus()
    vox = bd.voxelize(t, shape=(30, 30, 10), chunks=30)
    full = vox.occupancy.compute(scheduler="threads")
    occ = bd._occupancy(t, vox.pitch, None)
    part, _ = occ.classify(list(vox.origin), [11, 4, 3], [9, 20, 6])
    assert np.array_equal(part, full[11:20, 4:24, 3:9])
    far, (tested, _, _) = occ.classify([100.0, 0.0, 0.0], [0, 0, 0], [5, 5, 5])
    assert not far.any() and tested == 0


@pytest.mark.parametrize("kwargs, match", [
    (dict(shape=0, chunks=4), "shape must be a positive integer"),
    (dict(shape=(4, 4), chunks=4), "shape must be a positive integer"),
    (dict(shape=4, pitch=0.1, chunks=4), "exactly one of pitch= or shape="),
    (dict(pitch=-1.0, chunks=4), "pitch must be positive and finite"),
    (dict(pitch=np.nan, chunks=4), "pitch must be positive and finite"),
    (dict(pitch=(0.1, 0.1), chunks=4), "pitch must be positive and finite, one value or 3"),
    (dict(pitch=1e-19, chunks=4), "far beyond any grid"),
    (dict(shape=8, chunks=0), "chunks"),
    (dict(shape=8, chunks=2.5), "chunks"),
    (dict(shape=8, chunks=((3, 4), 8, 8)), "chunks"),
    (dict(shape=8, chunks=4, tol=0.0), "tol must be one positive finite number"),
    (dict(shape=8, chunks=4, tol=np.inf), "tol must be one positive finite number"),
    (dict(shape=8, chunks=4, tol=[1e-9, 1e-9]), "tol must be one positive finite number"),
])
def test_bad_input_is_refused_before_any_work(kwargs, match, monkeypatch):
    # refused before the occupancy test is built (the first work) and before any block
    monkeypatch.setattr(bd, "_occupancy", lambda *a, **k: pytest.fail("the occupancy test was built"))
    monkeypatch.setattr(bd, "_voxel_block", lambda *a, **k: pytest.fail("a block ran"))
    with pytest.raises(ValueError, match=match):
        bd.voxelize(shapes.torus(), **kwargs)


def test_wrong_kinds():
    with pytest.raises(TypeError, match="solid must be a BSplineSolid"):
        bd.voxelize(paper.ring_surface(), shape=4, chunks=4)
    flat = bsolid.BSplineSolid(np.zeros((2, 2, 2, 2)) + np.arange(2)[:, None, None, None], degree=1)
    with pytest.raises(ValueError, match="3-D"):
        bd.voxelize(flat, shape=4, chunks=4)
    with pytest.raises(ValueError, match="pitch"):
        _core.Occupancy(shapes.torus()._s, [0.1, 0.0, 0.1])


def test_in_memory_voxelize_is_the_same_without_dask():
    for name in ("torus", "NURBS example (folds)", "helix"):
        s = SOLIDS[name]()
        mem = s.voxelize(shape=(18, 21, 9))
        lazy = bd.voxelize(s, shape=(18, 21, 9), chunks=(7, 21, 4))
        assert isinstance(mem.occupancy, np.ndarray) and mem.occupancy.dtype == bool
        assert mem.occupancy.tobytes() == lazy.occupancy.compute(scheduler="threads").tobytes()
        assert np.array_equal(mem.origin, lazy.origin) and np.array_equal(mem.pitch, lazy.pitch)
    vox = shapes.torus().voxelize(pitch=(0.2, 0.25, 0.5))
    assert vox.occupancy.shape == (30, 24, 4)
    for kwargs, match in [(dict(), "exactly one of pitch= or shape="), (dict(shape=-2), "shape must be"),
                          (dict(shape=4, tol=-1.0), "tol must be one positive")]:
        with pytest.raises(ValueError, match=match):
            shapes.torus().voxelize(**kwargs)
    with pytest.raises(TypeError, match="pitch must hold real numbers"):
        shapes.torus().voxelize(pitch="a")


def test_a_voxel_grid_above_the_size_limit_is_refused_before_any_work(monkeypatch):
    import bsolid.analysis as an

    monkeypatch.setattr(an, "_occupancy", lambda *a: pytest.fail("the test was built"))
    with pytest.raises(ValueError, match=r"shape: the occupancy \(4000 x 4000 x 4000 voxels\) would need .*bsolid.dask.voxelize computes it in chunks"):
        shapes.torus().voxelize(shape=4000)


def test_bsolid_voxelize_writes_npz_and_zarr(tmp_path, capsys):
    from bsolid.cli import main

    t = shapes.torus()
    model = tmp_path / "torus.json"
    bsolid.save(model, t)
    assert main(["voxelize", str(model), "-o", str(tmp_path / "t.npz"), "--shape", "30", "30", "10"]) == 0
    assert "30 x 30 x 10 voxels" in capsys.readouterr().out
    with np.load(tmp_path / "t.npz") as f:
        want = t.voxelize(shape=(30, 30, 10))
        assert f["occupancy"].tobytes() == want.occupancy.tobytes()
        assert np.array_equal(f["origin"], want.origin) and np.array_equal(f["pitch"], want.pitch)
    zarr = pytest.importorskip("zarr")
    out = tmp_path / "t.zarr"
    assert main(["voxelize", str(model), "-o", str(out), "--pitch", "0.25", "--chunks", "8"]) == 0
    z = zarr.open(str(out), mode="r")
    want = t.voxelize(pitch=0.25)
    assert np.asarray(z).tobytes() == want.occupancy.tobytes() and z.chunks == (8, 8, 8)
    assert z.attrs["origin"] == want.origin.tolist() and z.attrs["pitch"] == want.pitch.tolist()
    # bad input: one line, exit 2, nothing written
    before = sorted(p.name for p in tmp_path.iterdir())
    for argv, message in [
        (["-o", str(out), "--shape", "4"], "exists; pass --overwrite"),
        (["-o", str(tmp_path / "x.npy"), "--shape", "4"], "OUT.npz"),
        (["-o", str(tmp_path / "x.npz")], "exactly one of --shape"),
        (["-o", str(tmp_path / "x.npz"), "--shape", "4", "4"], "one number or three"),
        (["-o", str(tmp_path / "x.npz"), "--shape", "4", "--chunks", "2"], "--chunks is for OUT.zarr"),
        (["-o", str(tmp_path / "x.npz"), "--shape", "0"], "shape must be a positive integer"),
        (["-o", str(tmp_path / "x.npz"), "--pitch", "-1"], "pitch must be positive"),
        (["-o", str(tmp_path / "x.npz"), "--shape", "4", "--item", "nope"], "nope"),
    ]:
        assert main(["voxelize", str(model), *argv]) == 2
        err = capsys.readouterr().err
        assert err.startswith("bsolid voxelize: ") and message in err and err.count("\n") == 1, err
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert main(["voxelize", str(model), "-o", str(out), "--shape", "4", "--overwrite"]) == 0
    assert zarr.open(str(out), mode="r").shape == (4, 4, 4)


def test_extreme_solids_voxelize_or_say_why():
    g = np.stack(np.meshgrid(*[np.linspace(0, 1, 3)] * 3, indexing="ij"), axis=-1)
    for scale in (1e300, 1e-300):
        assert bsolid.BSplineSolid(g * scale, degree=2).voxelize(shape=4).occupancy.all()
    assert bsolid.BSplineSolid(g + 1e12, degree=2).voxelize(shape=4).occupancy.all()
    wide = g.copy()
    wide[..., 0] *= 1e308
    wide[0, ..., 0] = -1e308
    with pytest.raises(ValueError, match="wider than the largest float"):
        bsolid.BSplineSolid(wide, degree=1).voxelize(shape=4)
