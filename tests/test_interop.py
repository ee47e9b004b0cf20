"""Peers' formats: files made by the real geomdl and splinepy, loaded into
bsolid and compared at random points to 1e-12, and the other way round."""

import numpy as np
import pytest

import bsolid
from bsolid import io, paper, shapes

geomdl = pytest.importorskip("geomdl")
splinepy = pytest.importorskip("splinepy")
from geomdl import NURBS, exchange  # noqa: E402


def _random_volume(seed, rational=True):
    rng = np.random.default_rng(seed)
    su, sv, sw = 4, 3, 5
    pu, pv, pw = 2, 1, 3
    v = NURBS.Volume()
    v.degree_u, v.degree_v, v.degree_w = pu, pv, pw
    v.ctrlpts_size_u, v.ctrlpts_size_v, v.ctrlpts_size_w = su, sv, sw
    pts = rng.normal(size=(su * sv * sw, 3))
    w = rng.uniform(0.5, 2, su * sv * sw) if rational else np.ones(su * sv * sw)
    v.ctrlptsw = [[*(p * wi), wi] for p, wi in zip(pts, w)]

    def kv(n, p):
        inner = np.sort(rng.uniform(0.1, 0.9, n - p - 1))
        return [0.0] * (p + 1) + inner.tolist() + [1.0] * (p + 1)

    v.knotvector_u, v.knotvector_v, v.knotvector_w = kv(su, pu), kv(sv, pv), kv(sw, pw)
    return v


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_geomdl_volume_into_bsolid(tmp_path, seed):
    v = _random_volume(seed)
    path = tmp_path / "v.json"
    exchange.export_json(v, str(path))
    (s,) = io.read_any(path)
    x = np.random.default_rng(seed).uniform(0, 1, (50, 3))
    ref = np.array(v.evaluate_list([tuple(p) for p in x]))
    np.testing.assert_allclose(s.evaluate(x), ref, rtol=0, atol=1e-12)


def test_bsolid_into_geomdl(tmp_path):
    s = paper.nurbs_example()
    path = tmp_path / "g.json"
    io.write_geomdl(path, s)
    (v,) = exchange.import_json(str(path))
    x = np.random.default_rng(5).uniform(0, 1, (50, 3))
    np.testing.assert_allclose(np.array(v.evaluate_list([tuple(p) for p in x])), s.evaluate(x), rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="geomdl has no closed"):
        io.write_geomdl(tmp_path / "t.json", shapes.torus())
    io.write_geomdl(tmp_path / "t.json", shapes.torus().clamped())
    (t,) = io.read_geomdl(tmp_path / "t.json")
    np.testing.assert_allclose(t.evaluate(x), shapes.torus().evaluate(x), rtol=0, atol=1e-12)


def test_splinepy_both_ways(tmp_path):
    rng = np.random.default_rng(3)
    sizes = [3, 4, 5]
    cps = rng.normal(size=(np.prod(sizes), 3))
    w = rng.uniform(0.5, 2, (np.prod(sizes), 1))
    kvs = [[0, 0, 0.4, 1, 1], [0, 0, 0, 0.3, 1, 1, 1], [0, 0, 0, 0, 0.5, 1, 1, 1, 1]]
    sp = splinepy.NURBS(degrees=[1, 2, 3], knot_vectors=kvs, control_points=cps, weights=w)
    path = tmp_path / "sp.json"
    splinepy.io.json.export(str(path), [sp, splinepy.BSpline(degrees=[2], knot_vectors=[[0, 0, 0, 1, 1, 1]], control_points=rng.normal(size=(3, 2)))])
    a, b = io.read_any(path)
    x = rng.uniform(0, 1, (60, 3))
    np.testing.assert_allclose(a.evaluate(x), sp.evaluate(x), rtol=0, atol=1e-12)
    # and back: bsolid writes, splinepy reads
    out = tmp_path / "back.json"
    io.write_splinepy(out, [a, b, paper.ring_solid()])
    back = splinepy.io.json.load(str(out))
    np.testing.assert_allclose(back[0].evaluate(x), a.evaluate(x), rtol=0, atol=1e-12)
    y = rng.uniform([0, 0, 0], [1, 7, 1], (60, 3))
    np.testing.assert_allclose(back[2].evaluate(y), paper.ring_solid().evaluate(y), rtol=0, atol=1e-12)


def test_unknown_json_is_a_file_format_error(tmp_path):
    p = tmp_path / "x.json"
    p.write_text('{"hello": 1}')
    with pytest.raises(io.FileFormatError, match="neither a bsolid, a geomdl nor a splinepy JSON file"):
        io.read_any(p)
    p.write_text('{"shape": {"type": "volume", "data": [{"degree_u": 1}]}}')
    with pytest.raises(io.FileFormatError, match=r"x\.json: shape\.data\[0\] is missing the field 'degree_v'"):
        io.read_any(p)
