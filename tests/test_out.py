"""evaluate_grid(..., out=array): a user's array (numpy or np.memmap) filled
in place, bit for bit the in-memory result, outside the size limit of the
result; a wrong out= is a ValueError before any work."""

import os

import numpy as np
import pytest

import bsolid
from bsolid import shapes


def surface():
    return bsolid.BSplineSurface(
        np.random.default_rng(3).normal(size=(5, 4, 3)), degree=(3, 2)
    )


CASES = [
    ("solid", shapes.torus, 3),
    ("surface", surface, 2),
    ("curve", lambda: bsolid.BSplineCurve(np.random.default_rng(4).normal(size=(6, 2)), degree=3), 1),
]


def grids(ndir, n=(23, 17, 11)):
    return [np.linspace(0, 1, n[d]) ** (1 + 0.3 * d) for d in range(ndir)]


@pytest.mark.parametrize("name, make, ndir", CASES, ids=[c[0] for c in CASES])
@pytest.mark.parametrize("deriv", [None, "first"])
def test_out_memmap_equals_in_memory_bit_for_bit(tmp_path, name, make, ndir, deriv):
    s = make()
    g = grids(ndir)
    d = None if deriv is None else [1] + [0] * (ndir - 1)
    expected = s.evaluate_grid(*g, deriv=d)
    out = np.memmap(tmp_path / "grid.f64", dtype=np.float64, mode="w+", shape=expected.shape)
    got = s.evaluate_grid(*g, deriv=d, out=out)
    assert got is out
    np.testing.assert_array_equal(out, expected)
    out.flush()
    del got, out
    back = np.memmap(tmp_path / "grid.f64", dtype=np.float64, mode="r", shape=expected.shape)
    assert back.tobytes() == expected.tobytes()


def test_out_numpy_array_is_filled_in_place():
    s = shapes.torus()
    g = grids(3)
    out = np.full((23, 17, 11, 3), np.nan)
    assert s.evaluate_grid(*g, out=out) is out
    assert out.tobytes() == s.evaluate_grid(*g).tobytes()


def test_out_zero_derivative_is_zeros():
    s = bsolid.BSplineCurve(np.random.default_rng(4).normal(size=(6, 2)), degree=1)
    out = np.full((7, 2), np.nan)
    s.evaluate_grid(np.linspace(0, 1, 7), deriv=[2], out=out)
    assert (out == 0).all()


def test_out_bypasses_the_result_size_limit(tmp_path):
    s = shapes.torus()
    g = grids(3, (40, 30, 20))  # 40 x 30 x 20 x 3 x 8 = 576000 bytes
    expected = s.evaluate_grid(*g)
    limit = 20_000 * max(os.cpu_count() or 1, 5)  # the working memory is about 7 kB per thread
    if limit >= expected.nbytes:
        pytest.skip("too many threads for this limit")
    old = bsolid.set_limits(max_bytes=limit)
    try:
        message = (
            r"^u, v, w: the result \(40 x 30 x 20 x 3 float64 values\) would need 576000 bytes, "
            rf"above the limit of {limit} bytes \(.*\); evaluate_grid\(\.\.\., out=np\.memmap\(\.\.\.\)\) "
            r"fills a file instead, or bsolid\.dask\.evaluate_grid computes it in chunks$"
        )
        with pytest.raises(ValueError, match=message):
            s.evaluate_grid(*g)
        out = np.memmap(tmp_path / "grid.f64", dtype=np.float64, mode="w+", shape=expected.shape)
        s.evaluate_grid(*g, out=out)
    finally:
        bsolid.set_limits(**old)
    assert out.tobytes() == expected.tobytes()


def test_the_limit_message_of_other_requests_has_no_grid_advice():
    old = bsolid.set_limits(max_bytes=1000)
    try:
        with pytest.raises(ValueError, match=r"raises it\)$"):
            bsolid.BSplineCurve([[0.0], [1.0]]).evaluate(np.zeros(1000))
    finally:
        bsolid.set_limits(**old)


BAD = [
    ("wrong shape", lambda: np.empty((17, 23, 11, 3)), r"^out must have the grid's shape \(23, 17, 11, 3\) \(len\(u\), \.\.\., dim\), got \(17, 23, 11, 3\)$"),
    ("missing dim axis", lambda: np.empty((23, 17, 11)), r"^out must have the grid's shape \(23, 17, 11, 3\) .*, got \(23, 17, 11\)$"),
    ("float32", lambda: np.empty((23, 17, 11, 3), dtype=np.float32), r"^out must have dtype float64, got float32$"),
    ("int64", lambda: np.empty((23, 17, 11, 3), dtype=np.int64), r"^out must have dtype float64, got int64$"),
    ("read-only", lambda: _read_only(np.empty((23, 17, 11, 3))), r"^out must be writable, got a read-only array$"),
    ("transposed", lambda: np.empty((3, 11, 17, 23)).T, r"^out must be C-contiguous, got a strided view$"),
    ("a list", lambda: [0.0] * (23 * 17 * 11 * 3), r"^out must be a numpy array \(or numpy\.memmap\), got list$"),
]


def _read_only(a):
    a.setflags(write=False)
    return a


@pytest.mark.parametrize("name, make, message", BAD, ids=[b[0] for b in BAD])
@pytest.mark.parametrize("deriv", [None, [0, 1, 0]])
def test_bad_out_is_a_value_error_before_any_work(name, make, message, deriv):
    with pytest.raises(ValueError, match=message):
        shapes.torus().evaluate_grid(*grids(3), deriv=deriv, out=make())


def test_bad_out_is_refused_even_for_a_grid_above_the_limit():
    # the out= rules come first: a wrong out= is not a size error
    old = bsolid.set_limits(max_bytes=100)
    try:
        with pytest.raises(ValueError, match=r"^out must have dtype float64, got float32$"):
            shapes.torus().evaluate_grid(*grids(3), out=np.empty((23, 17, 11, 3), dtype=np.float32))
    finally:
        bsolid.set_limits(**old)


def test_out_sharing_memory_with_a_grid_is_refused():
    buf = np.linspace(0, 1, 10 * 2)
    u = buf[:10]
    with pytest.raises(ValueError, match=r"^out must not share memory with u, v, w"):
        bsolid.BSplineCurve(np.random.default_rng(4).normal(size=(6, 2)), degree=3).evaluate_grid(u, out=buf.reshape(10, 2))


def test_bad_parameter_with_out_is_the_usual_error():
    out = np.full((23, 17, 11, 3), np.nan)
    g = grids(3)
    g[1] = g[1].copy()
    g[1][4] = 2.0
    with pytest.raises(ValueError, match=r"v\[4\]"):
        shapes.torus().evaluate_grid(*g, out=out)


def test_out_still_checks_the_working_memory_of_a_block():
    # out= skips only the check of the result: a row of u whose working
    # memory is above the limit (a rational derivative on a 400 x 400 v, w
    # plane: several MB per thread) is still refused, the value is not
    s = shapes.torus()
    u, v = np.array([0.3]), np.linspace(0, 1, 400)
    out = np.empty((1, 400, 400, 3))  # 3.84 MB, above the limit below
    limit = 200_000 * max(os.cpu_count() or 1, 2)  # the value needs about 130 kB per thread
    if limit >= out.nbytes:
        pytest.skip("too many threads for this limit")
    old = bsolid.set_limits(max_bytes=limit)
    try:
        with pytest.raises(ValueError, match=r"^u, v, w: the result \(1 x 400 x 400 x 3 float64 values\)"):
            s.evaluate_grid(u, v, v)
        assert s.evaluate_grid(u, v, v, out=out) is out
        with pytest.raises(ValueError, match=r"^u, v, w: the grid's working memory \(\d+ threads x \d+ float64 values\) would need \d+ bytes, above the limit"):
            s.evaluate_grid(u, v, v, deriv=[0, 1, 0], out=out)
    finally:
        bsolid.set_limits(**old)
    assert out.tobytes() == s.evaluate_grid(u, v, v).tobytes()
