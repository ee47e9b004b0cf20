"""A spline that is the result of an operation evaluates from its homogeneous
net; pickles and copies carry that net, so they evaluate bit for bit the same
(the derived control points alone would rebuild a net that differs in the
last bit)."""

import copy
import pickle

import numpy as np
import pytest

import bsolid
from bsolid import shapes


def _results():
    t = shapes.torus()
    return [
        t.refine(u=[0.3, 0.7]).elevate_degree(v=1),
        t.insert_knot(w=0.4, times=2),
        shapes.sphere().elevate_degree(u=2),
        bsolid.BSplineCurve([[0, 0], [1, 2], [3, 1], [4, 0]], weights=[1, 0.3, 2, 1]).refine([0.1, 0.2, 0.9]),
    ]


@pytest.mark.parametrize("s", _results(), ids=["torus-refined", "torus-knots", "sphere-elevated", "nurbs-curve"])
def test_pickle_and_copy_evaluate_bit_for_bit(s):
    nd = s._NDIR
    lo = np.array([d[0] for d in ([s.domain] if nd == 1 else s.domain)])
    hi = np.array([d[1] for d in ([s.domain] if nd == 1 else s.domain)])
    x = lo + (hi - lo) * np.random.default_rng(1).uniform(0, 1, (500, nd))
    if nd == 1:
        x = x[:, 0]
    want = s.evaluate(x).tobytes()
    for c in (pickle.loads(pickle.dumps(s)), copy.deepcopy(s), copy.copy(s)):
        assert type(c) is type(s)
        assert c.evaluate(x).tobytes() == want
        assert c == s
        assert np.asarray(c.control_points).tobytes() == np.asarray(s.control_points).tobytes()


def test_a_spline_from_control_points_pickles_its_points():
    t = shapes.torus()
    assert t._net_state() is None
    assert pickle.loads(pickle.dumps(t)) == t


@pytest.mark.parametrize("change, message", [
    (lambda st: st.update(net=st["net"][:-1]), r"net has 1199 values, but its shape \(3, 10, 10, 4\) needs 1200"),
    (lambda st: st.update(weight_scale=3.0), "power of two"),
    (lambda st: st["net"].__setitem__(3, -1.0), "weights must be positive"),
    (lambda st: st["net"].__setitem__(0, np.nan), "net must be finite"),
    (lambda st: st["knots"][0].reverse(), "knot"),
])
def test_a_bad_net_is_refused(change, message):
    s = shapes.torus().refine(u=[0.5])
    st = s._net_state()
    st["net"] = np.array(st["net"])
    change(st)
    from bsolid.splines import _rebuild_from_net
    with pytest.raises(ValueError, match=message):
        _rebuild_from_net(type(s), st)
