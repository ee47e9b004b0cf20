"""G+Smo XML: written by bsolid, read back by bsolid and by splinepy's G+Smo
reader (an independent one), equal at random points to 1e-12."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bsolid import gismo, io, paper, shapes
from strategies import random_params, scale, splines

splinepy_gismo = pytest.importorskip("splinepy.io.gismo")


@settings(max_examples=40, deadline=None)
@given(splines(), st.integers(0, 2**32 - 1))
def test_round_trip_through_bsolid(tmp_path_factory, s, seed):
    path = tmp_path_factory.mktemp("g") / "s.xml"
    gismo.write_gismo(path, [s])
    (t,) = gismo.read_gismo(path)
    x = random_params(s, 20, seed)
    x = x[:, 0] if s._NDIR == 1 else x
    np.testing.assert_allclose(t.evaluate(x), s.evaluate(x), rtol=0, atol=1e-12 * scale(s))


@pytest.mark.parametrize("make", [lambda: shapes.torus(), lambda: shapes.cylinder(2.0, inner_radius=1.0), lambda: paper.nurbs_example(),
                                  lambda: paper.first_example(), lambda: shapes.torus().boundary()[1], lambda: paper.ring_surface(),
                                  lambda: shapes.sphere().refine(u=[0.3]).elevate_degree(w=1)])
def test_splinepy_reads_what_bsolid_writes(tmp_path, make):
    s = make()
    path = tmp_path / "s.xml"
    gismo.write_gismo(path, [s, s])
    mp = splinepy_gismo.load(str(path), load_options=False)
    assert len(mp.patches) == 2
    sp = mp.patches[0]
    rng = np.random.default_rng(5)
    nd = s._NDIR
    lo = np.array([d[0] for d in np.atleast_2d(s.domain)])
    hi = np.array([d[1] for d in np.atleast_2d(s.domain)])
    x = lo + rng.random((50, nd)) * (hi - lo)
    np.testing.assert_allclose(sp.evaluate(x), s.evaluate(x), rtol=0, atol=1e-12 * np.abs(s.control_points).max())
    # and bsolid reads what splinepy writes (B64 too)
    out = tmp_path / "back.xml"
    from splinepy.multipatch import Multipatch

    splinepy_gismo.export(str(out), Multipatch([sp]), as_base64=True)
    t = gismo.read_gismo(out)[0]
    np.testing.assert_allclose(t.evaluate(x), s.evaluate(x), rtol=0, atol=1e-12 * np.abs(s.control_points).max())


def test_bad_files(tmp_path):
    p = tmp_path / "bad.xml"
    p.write_text("<xml><Geometry type='TensorBSpline3' id='0'><Basis type='TensorBSplineBasis3'></Basis></Geometry></xml>")
    with pytest.raises(io.FileFormatError, match="needs 3 knot vector"):
        gismo.read_gismo(p)
    p.write_text("<xml><Geometry type='Mesh' id='0'/></xml>")
    with pytest.raises(io.FileFormatError, match="Geometry type 'Mesh' is not a tensor B-spline"):
        gismo.read_gismo(p)
    p.write_text("not xml")
    with pytest.raises(io.FileFormatError, match="not an XML file"):
        gismo.read_gismo(p)
    with pytest.raises(ValueError, match="splines must hold at least one spline"):
        gismo.write_gismo(tmp_path / "x.xml", [])
    with pytest.raises(TypeError, match=r"splines\[0\] must be a BSplineCurve"):
        gismo.write_gismo(tmp_path / "x.xml", ["torus"])
