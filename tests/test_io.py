"""bsolid's JSON format: bitwise round trips, atomic writes, and a corpus of
malformed files, each with its expected message."""

import json
import os
import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import bsolid
from bsolid import io, shapes
from strategies import splines


def _same_bits(a, b):
    assert type(a) is type(b)
    assert a.degree == b.degree and a.closed == b.closed
    ka = [a.knots] if a._NDIR == 1 else a.knots
    kb = [b.knots] if b._NDIR == 1 else b.knots
    for x, y in zip(ka, kb):
        assert np.asarray(x).tobytes() == np.asarray(y).tobytes()
    assert a.control_points.tobytes() == b.control_points.tobytes()
    assert (a.weights is None) == (b.weights is None)
    if a.weights is not None:
        assert a.weights.tobytes() == b.weights.tobytes()


@given(s=splines())
def test_round_trip_is_bitwise(tmp_path_factory, s):
    path = tmp_path_factory.mktemp("rt") / "s.json"
    bsolid.save(path, s, name="x", metadata={"note": "ü", "n": [1, 2.5]})
    back = bsolid.load(path)
    _same_bits(s, back)
    entry = bsolid.load_model(path)[0]
    assert entry.name == "x"
    assert json.loads(path.read_text(encoding="utf-8"))["metadata"] == {"note": "ü", "n": [1, 2.5]}
    # per-spline metadata travels with an Entry
    bsolid.save(path, [io.Entry("y", s, {"k": 1})])
    assert bsolid.load_model(path)[0].metadata == {"k": 1}
    _same_bits(s, bsolid.from_dict(bsolid.to_dict(s))[0].spline)


def test_awkward_floats_survive(tmp_path):
    vals = np.array([0.1, 1 / 3, 2.0**-1074, 1.7976931348623157e308, -0.0, 5e-324, 123456789.123456789])
    knots = [0.0, 0.0] + list(np.cumsum(np.full(5, 0.1))) + [0.6, 0.6]  # 0.1 + 0.1 + 0.1 ... as floats add up
    c = bsolid.BSplineCurve(np.stack([vals, vals[::-1]], axis=1), degree=1, knots=knots)
    path = tmp_path / "c.json"
    bsolid.save(path, c)
    _same_bits(c, bsolid.load(path))


def test_model_with_several_splines(tmp_path):
    path = tmp_path / "m.json"
    bsolid.save(path, {"torus": shapes.torus(), "box": shapes.box(), "curve": bsolid.BSplineCurve([[0, 0], [1, 1]])}, metadata={"author": "me"})
    entries = bsolid.load_model(path)
    assert [e.name for e in entries] == ["torus", "box", "curve"]
    with pytest.raises(bsolid.FileFormatError, match=r"m\.json: holds 3 splines, load\(\) reads a file of one; load_model\(path\) reads them all"):
        bsolid.load(path)
    assert [type(s).__name__ for s in entries.splines] == ["BSplineSolid", "BSplineSolid", "BSplineCurve"]
    doc = json.loads(path.read_text())
    assert doc["format"] == "bsolid" and doc["version"] == 1 and doc["metadata"] == {"author": "me"}


def test_knots_are_stored_as_given(tmp_path):
    s = bsolid.BSplineCurve(np.zeros((4, 2)), degree=2, knots=[10, 10, 10, 10.5, 12.25, 12.25, 12.25])
    path = tmp_path / "k.json"
    bsolid.save(path, s)
    assert json.loads(path.read_text())["items"][0]["knots"] == [[10.0, 10.0, 10.0, 10.5, 12.25, 12.25, 12.25]]


def test_nan_is_never_written_and_failed_save_keeps_the_old_file(tmp_path):
    path = tmp_path / "keep.json"
    bsolid.save(path, shapes.box())
    before = path.read_bytes()
    with pytest.raises(ValueError, match="NaN and infinity are never written"):
        bsolid.save(path, shapes.torus(), metadata={"bad": float("nan")})
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.json"]


GOOD = None


def _good():
    return bsolid.to_dict(bsolid.BSplineSolid(np.arange(24, dtype=float).reshape(2, 2, 2, 3), weights=np.ones((2, 2, 2))))


def _edit(fn):
    d = _good()
    fn(d)
    return json.dumps(d)


def test_every_degree_the_core_builds_is_saved_and_loaded(tmp_path):
    # the degree rule is the core's alone: the highest degree it builds goes
    # through a file bit for bit, and a file with one it does not build is
    # refused with the core's own message (the reader had a copy of the rule)
    top = bsolid._limits.MAX_DEGREE
    c = bsolid.BSplineCurve(np.random.default_rng(1).random((top + 3, 2)), degree=top)
    path = tmp_path / "c.json"
    io.save(path, c)
    _same_bits(io.load(path), c)
    with pytest.raises(ValueError) as core:
        bsolid.BSplineCurve(np.zeros((top + 3, 2)), degree=top + 1)
    d = json.loads(path.read_text())
    d["items"][0]["degree"] = [top + 1]
    d["items"][0]["knots"] = [[0.0] * (top + 2) + [0.5] + [1.0] * (top + 2)]
    path.write_text(json.dumps(d))
    with pytest.raises(io.FileFormatError, match=r"items\[0\]: " + re.escape(str(core.value)) + "$"):
        io.load(path)


CORPUS = [
    ("malformed", '{"format": "bsolid", "version": 1, "items": [', r"malformed JSON at line 1 column \d+.*\(the file is truncated\)"),
    ("garbage", "this is not json", r"malformed JSON at line 1 column 1"),
    ("empty", "", r"malformed JSON.*truncated"),
    ("not utf8", b"\xff\xfe\x00", r"not UTF-8 text"),
    ("nan token", json.dumps(_good()).replace('"control_points": [[[[0.0', '"control_points": [[[[NaN'), r"NaN is not a number: NaN and infinity are not allowed"),
    ("infinity token", json.dumps(_good()).replace('[[[[0.0', '[[[[-Infinity'), r"-Infinity is not a number"),
    ("overflow", json.dumps(_good()).replace('[[[[0.0', '[[[[1e999'), r"the number 1e999 overflows float64"),
    ("duplicate key", json.dumps(_good()).replace('"version": 1', '"version": 1, "version": 1'), r"duplicate key 'version'"),
    ("missing field", _edit(lambda d: d["items"][0].pop("knots")), r"items\[0\] is missing the field 'knots'"),
    ("missing format", _edit(lambda d: d.pop("format")), r"missing the field 'format' \(is it a bsolid file\?\)"),
    ("unknown version", _edit(lambda d: d.update(version=7)), r"unknown version 7: this bsolid reads version 1"),
    ("version type", _edit(lambda d: d.update(version="1")), r"version must be an integer, got a string"),
    ("wrong kind", _edit(lambda d: d["items"][0].update(kind="volume")), r"items\[0\]\.kind must be 'curve', 'surface' or 'solid', got 'volume'"),
    ("string point", _edit(lambda d: d["items"][0]["control_points"][1][0].__setitem__(1, ["a", 0, 0])), r"items\[0\]\.control_points\[1\]\[0\]\[1\]\[0\] must be a number, got a string"),
    ("bool point", _edit(lambda d: d["items"][0]["control_points"][0][0][0].__setitem__(2, True)), r"control_points\[0\]\[0\]\[0\]\[2\] must be a number, got a boolean"),
    ("ragged", _edit(lambda d: d["items"][0]["control_points"][1][1].pop()), r"items\[0\]\.control_points\[1\] .*not rectangular|control_points\[1\]\[1\] has shape"),
    ("too shallow", _edit(lambda d: d["items"][0].update(control_points=[[1.0, 2.0]])), r"items\[0\]\.control_points\[0\]\[0\] must be an array, got float"),
    ("weights shape", _edit(lambda d: d["items"][0].update(weights=[[1.0, 1.0], [1.0, 1.0]])), r"items\[0\]\.weights\[0\]\[0\] must be an array"),
    ("knot count", _edit(lambda d: d["items"][0]["knots"][2].pop()), r"items\[0\]: w-direction has 2 control points and degree 1, so it needs 4 knots, got 3$"),
    ("degree type", _edit(lambda d: d["items"][0]["degree"].__setitem__(0, 1.5)), r"items\[0\]\.degree\[0\] must be an integer, got float"),
    ("degree absurd", _edit(lambda d: d["items"][0]["degree"].__setitem__(0, 10**9)), r"items\[0\]: u-direction degree must be at most 64, got 1000000000$"),
    ("bad weight", _edit(lambda d: d["items"][0]["weights"][0][0].__setitem__(0, -1.0)), r"items\[0\]: weights must be positive, got -1 at \[0, 0, 0\]"),
    ("decreasing knots", _edit(lambda d: d["items"][0]["knots"].__setitem__(0, [0.0, 1.0, 0.5, 1.0])), r"items\[0\]: u-direction knots must be non-decreasing"),
    ("items empty", _edit(lambda d: d.update(items=[])), r"items must hold at least one spline"),
    ("items type", _edit(lambda d: d.update(items={})), r"items must be an array, got an object"),
    ("not an object", "[1, 2, 3]", r"the document must be a JSON object, got an array"),
    ("deep nesting", "[" * 100000 + "]" * 100000, r"nested too deeply|must be a JSON object"),
    ("huge integer", json.dumps(_good()).replace('[[[[0.0', '[[[[' + "9" * 5000), r"Exceeds the limit|integer|digits"),
]


@pytest.mark.parametrize("text, match", [c[1:] for c in CORPUS], ids=[c[0] for c in CORPUS])
def test_malformed_files_give_one_error_type(tmp_path, text, match):
    path = tmp_path / "bad.json"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    with pytest.raises(io.FileFormatError, match=match) as info:
        bsolid.load(path)
    assert str(path) in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(io.FileFormatError, match="cannot be read"):
        bsolid.load(tmp_path / "nope.json")


@given(st.binary(max_size=300))
def test_loader_never_raises_anything_else(data):
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        p = os.path.join(d, "x.json")
        with open(p, "wb") as fh:
            fh.write(data)
        try:
            bsolid.load(p)
        except io.FileFormatError:
            pass


@given(st.recursive(st.none() | st.booleans() | st.floats(allow_nan=False) | st.integers() | st.text(max_size=5),
                    lambda c: st.lists(c, max_size=4) | st.dictionaries(st.sampled_from(["format", "version", "items", "kind", "degree", "knots", "closed", "control_points", "weights", "name"]), c, max_size=6),
                    max_leaves=30))
def test_loader_on_arbitrary_json(doc):
    try:
        bsolid.from_dict({"format": "bsolid", "version": 1, "items": [doc]} if isinstance(doc, dict) else doc)
    except io.FileFormatError:
        pass


def test_absurd_sizes_are_refused(tmp_path, monkeypatch):
    path = tmp_path / "big.json"
    bsolid.save(path, shapes.torus())
    monkeypatch.setattr(io, "MAX_NUMBERS", 100)
    with pytest.raises(io.FileFormatError, match=r"more than 100 numbers in one file"):
        bsolid.load(path)
    monkeypatch.setattr(io, "MAX_FILE_BYTES", 1000)
    with pytest.raises(io.FileFormatError, match=r"more than the limit of 1000"):
        bsolid.load(path)


def _refined_nurbs():
    # the torus is rational; refinement computes a new homogeneous net (w P, w)
    # from which the object evaluates, and derives the control points from it
    return shapes.torus().refine(u=[0.1, 0.37, 0.55], v=[0.3, 0.71])


def _params(s, n=500):
    lo, hi = np.array(s.domain).T
    return lo + np.random.default_rng(7).uniform(0, 1, (n, 3)) * (hi - lo)


def test_refined_nurbs_round_trips_its_user_data(tmp_path):
    s = _refined_nurbs()
    path = tmp_path / "r.json"
    bsolid.save(path, s)
    _same_bits(s, bsolid.load(path))


def test_refined_nurbs_evaluates_bit_for_bit_after_save_load_and_pickle(tmp_path):
    # the file stores the homogeneous net the object evaluates from (the
    # derived control points alone rebuild a net that differs in the last bit)
    import copy
    import pickle

    s = _refined_nurbs()
    x = _params(s)
    want = s.evaluate(x).tobytes()
    path = tmp_path / "r.json"
    bsolid.save(path, s)
    assert bsolid.load(path).evaluate(x).tobytes() == want
    assert pickle.loads(pickle.dumps(s)).evaluate(x).tobytes() == want
    assert copy.deepcopy(s).evaluate(x).tobytes() == want


def test_a_stale_net_gives_way_to_edited_points(tmp_path):
    s = _refined_nurbs()
    path = tmp_path / "r.json"
    bsolid.save(path, s)
    doc = json.loads(path.read_text())
    assert "homogeneous" in doc["items"][0]
    assert "homogeneous" not in bsolid.to_dict(shapes.torus())["items"][0]  # built from points: they are the net
    doc["items"][0]["control_points"][0][0][0][0] += 0.5  # edited by hand
    path.write_text(json.dumps(doc))
    back = bsolid.load(path)
    assert back.control_points[0, 0, 0, 0] == s.control_points[0, 0, 0, 0] + 0.5
    for edit, match in [(lambda h: h.update(net=h["net"][:-1]), r"items\[0\]\.homogeneous: net has 2399 values, but its shape \(5, 12, 10, 4\) needs 2400"),
                        (lambda h: h.update(weight_scale=3.0), r"items\[0\]\.homogeneous: .*power of two"),
                        (lambda h: h["net"].__setitem__(0, "1"), r"items\[0\]\.homogeneous\.net\[0\] must be a number, got a string"),
                        (lambda h: h.update(weight_scale=True), r"items\[0\]\.homogeneous\.weight_scale must be a number, got a boolean")]:
        d = json.loads(json.dumps(doc))
        edit(d["items"][0]["homogeneous"])
        path.write_text(json.dumps(d))
        with pytest.raises(io.FileFormatError, match=match):
            bsolid.load(path)
