"""Fuzzing the readers (issue 10): the Wolfram reader on arbitrary text and on
mutated valid expressions raises only WLSyntaxError; the peers' readers on
mutated documents and the loader on truncated and bit-flipped files raise only
FileFormatError. The seeds live in tests/corpus/<format>/ (small, valid
files); hypothesis mutates them. Deterministic (the "ci" profile of
conftest.py derandomizes); BSOLID_HYPOTHESIS_EXAMPLES=N searches wider."""

import json
import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import bsolid
from bsolid import io, wl

CORPUS = Path(__file__).parent / "corpus"
EXAMPLES = 3 * settings().max_examples  # each reader call takes a millisecond or so
FUZZ = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _seeds(kind):
    files = sorted((CORPUS / kind).iterdir())
    assert files, f"no seeds in {CORPUS / kind}"
    return [f.read_bytes() for f in files]


WL_SEEDS = [s.decode() for s in _seeds("wl")]
GEOMDL_SEEDS = _seeds("geomdl")
SPLINEPY_SEEDS = _seeds("splinepy")
BSOLID_SEEDS = _seeds("bsolid")

# pieces a mutation inserts: the syntax the reader knows, and what breaks it
WL_PIECES = ["{", "}", "{{", "}}", ",", "(", ")", "[", "]", "^", "*^", "*^-", "`", "``", "-", "+", "*", "/", ".", " ",
             "Sqrt[", "N[", "Pi", "E", "(*", "*)", "x=", ";", "0", "9", "4095", "10^400", "10.^400", "9^4095", "(-8)^(1/3)",
             "1/0", "0.", "1*^999", "1*^99999", "#", "\u00e9"]
# whole list elements, inserted where an element may start
WL_ELEMENTS = st.one_of(
    st.sampled_from(["10.^400", "0.5^-5000.", "(-8)^(1/3)", "10^400*1.5", "N[10^400]", "9^4095", "(2^2000)^2000", "10^400",
                     "Sqrt[-1]", "0^-1", "1/3+1/7", "2^-1074.", "1.5`20.*^-3"]),
    st.builds(lambda k, n: {"signs": "-" * n + "1", "braces": "{" * n + "1" + "}" * n, "parens": "(" * n + "1" + ")" * n,
                            "powers": "2^" * n + "2", "roots": "Sqrt[" * n + "4" + "]" * n, "digits": "1" * (10 * n),
                            "exponent": "1*^" + "9" * (10 * n), "comments": "(*" * n + "*)" * n + "1"}[k],
              st.sampled_from(["signs", "braces", "parens", "powers", "roots", "digits", "exponent", "comments"]), st.integers(1, 1500)),
)
JSON_PIECES = ["{", "}", "[", "]", ",", ":", '"', "-", "1e999", "NaN", "true", "null", "0", "9" * 30, '""', "\\u0000", "\n"]


@st.composite
def _mutated(draw, seeds, pieces, max_ops=4, elements=None):
    """A seed with a few edits: delete, insert, duplicate or swap a span,
    truncate, repeat a piece; with ``elements``, also insert a whole element
    after a "{" or ","."""
    s = draw(st.sampled_from(seeds))
    ops = ["delete", "insert", "duplicate", "replace", "truncate", "repeat"] + ["element"] * (3 if elements is not None else 0)
    for _ in range(draw(st.integers(1, max_ops))):
        n = len(s)
        i = draw(st.integers(0, n))
        j = draw(st.integers(i, min(n, i + 40)))
        op = draw(st.sampled_from(ops))
        starts = [k + 1 for k, c in enumerate(s) if c in "{,"] if op == "element" else []
        if op == "element" and starts:
            k = draw(st.sampled_from(starts))
            s = s[:k] + draw(elements) + "," + s[k:]
        elif op == "element":
            s = draw(elements)
        elif op == "delete":
            s = s[:i] + s[j:]
        elif op == "insert":
            s = s[:i] + draw(st.sampled_from(pieces)) * draw(st.integers(1, 3)) + s[i:]
        elif op == "duplicate":
            s = s[:j] + s[i:j] * draw(st.integers(1, 20)) + s[j:]
        elif op == "repeat":  # deep nesting, long runs of signs or digits
            s = s[:i] + draw(st.sampled_from(pieces)) * draw(st.integers(50, 2000)) + s[i:]
        elif op == "replace":
            s = s[:i] + draw(st.sampled_from(pieces)) + s[j:]
        else:
            s = s[:i]
    return s


# ----- the Wolfram reader ------------------------------------------------------------------


def test_the_wl_seeds_read():
    for text in WL_SEEDS:
        wl.loads(text)


@FUZZ
@given(st.text(max_size=200))
def test_wl_on_arbitrary_text(text):
    try:
        wl.loads(text)
    except wl.WLSyntaxError:
        pass


@FUZZ
@given(_mutated(WL_SEEDS, WL_PIECES, elements=WL_ELEMENTS))
def test_wl_on_mutated_expressions(text):
    try:
        value = wl.loads(text)
    except wl.WLSyntaxError:
        return
    _all_numbers(value)


def _all_numbers(v):
    if isinstance(v, list):
        for x in v:
            _all_numbers(x)
    else:
        assert type(v) in (int, float), type(v)
        float(v)  # fits float64


# ----- the peers' readers ------------------------------------------------------------------


def _paths(doc, here=()):
    yield here
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, here + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _paths(v, here + (i,))


_HOSTILE = st.one_of(
    st.none(), st.booleans(), st.integers(-3, 70), st.integers(), st.floats(allow_nan=False, allow_infinity=False),
    st.text(max_size=4), st.sampled_from(["1", "1.5", "", "NURBS", "BSpline", "surface", "volume"]),
    st.just([]), st.just({}), st.lists(st.integers(-2, 5), max_size=5), st.lists(st.lists(st.floats(-2, 2), max_size=4), max_size=4),
)


def _at(doc, path):
    for k in path:
        doc = doc[k]
    return doc


@st.composite
def _mutated_doc(draw, seeds):
    """A peer's JSON document with a few structural edits: a node replaced by a
    hostile value, deleted, doubled, wrapped in a list or unwrapped, or a
    number retyped (as a string, a boolean, null)."""
    doc = json.loads(draw(st.sampled_from(seeds)))
    for _ in range(draw(st.integers(1, 3))):
        paths = list(_paths(doc))
        op = draw(st.sampled_from(["replace", "delete", "double", "double", "wrap", "unwrap", "retype", "retype", "retype"]))
        if op == "retype":
            paths = [p for p in paths if p and type(_at(doc, p)) in (int, float)] or paths
        path = draw(st.sampled_from(paths))
        if not path:
            doc = draw(_HOSTILE) if op == "replace" else doc
            continue
        parent = doc
        for k in path[:-1]:
            parent = parent[k]
        key = path[-1]
        node = parent[key]
        if op == "replace":
            parent[key] = draw(_HOSTILE)
        elif op == "retype":
            parent[key] = draw(st.sampled_from([str(node), True, False, None, [node], {"value": node}]))
        elif op == "delete":
            del parent[key]
        elif op == "double":
            parent[key] = node + node if isinstance(node, (list, str)) else (node * 2 if isinstance(node, (int, float)) and not isinstance(node, bool) else node)
        elif op == "wrap":
            parent[key] = [node]
        elif isinstance(node, list) and node:
            parent[key] = node[0]
    return json.dumps(doc).encode()


def _read_only_file_format_errors(tmp_path_factory, data, *readers):
    path = tmp_path_factory.mktemp("fz") / "f.json"
    path.write_bytes(data)
    for read in readers:
        try:
            out = read(path)
        except io.FileFormatError as exc:
            assert str(exc).startswith(f"{path}: "), str(exc)
            continue
        assert out, "a reader returned no spline"
        if read in (io.read_geomdl, io.read_splinepy):
            _matches_the_document(json.loads(data), out)


def _numbers(v):
    """The leaves of a nested list, which must all be JSON numbers."""
    if isinstance(v, list):
        return [x for item in v for x in _numbers(item)]
    assert type(v) in (int, float), f"{v!r} was read as a number"
    return [v]


def _matches_the_document(doc, splines):
    """What a peer's reader accepted holds exactly the document's numbers, in
    the document's counts: no reshaping into another dimension, no coercion."""
    if "shape" in doc:
        items = doc["shape"]["data"]
        rows = [d["control_points"]["points"] for d in items]
        knots = [[d[k] for k in ("knotvector", "knotvector_u", "knotvector_v", "knotvector_w") if k in d] for d in items]
        sizes = [[d[k] for k in ("size_u", "size_v", "size_w") if k in d] for d in items]
    else:
        items = doc["SplineList"]
        rows = [d["control_points"] for d in items]
        knots = [d["knot_vectors"] for d in items]
        sizes = [[len(k) - p - 1 for k, p in zip(d["knot_vectors"], d["degrees"])] for d in items]
    assert len(splines) == len(items)
    for s, r, kv, sz in zip(splines, rows, knots, sizes):
        assert s.dim == len(r[0]) and s.control_points.size == len(_numbers(r))
        if sz and "shape" in doc:
            assert list(s.shape) == sz
        elif sz:
            assert list(s.shape) == sz
        assert sum(len(_numbers(k)) for k in kv) == sum(len(k) for k in ([s.knots] if s._NDIR == 1 else s.knots))


def test_the_file_seeds_read():
    for seeds, read in ((GEOMDL_SEEDS, io.read_geomdl), (SPLINEPY_SEEDS, io.read_splinepy), (BSOLID_SEEDS, bsolid.load_model)):
        for data in seeds:
            import tempfile

            with tempfile.TemporaryDirectory() as d:
                p = Path(d) / "s.json"
                p.write_bytes(data)
                assert read(p) and io.read_any(p)


@FUZZ
@given(doc=_mutated_doc(GEOMDL_SEEDS))
def test_geomdl_reader_on_mutated_documents(tmp_path_factory, doc):
    _read_only_file_format_errors(tmp_path_factory, doc, io.read_geomdl, io.read_any)


@FUZZ
@given(doc=_mutated_doc(SPLINEPY_SEEDS))
def test_splinepy_reader_on_mutated_documents(tmp_path_factory, doc):
    _read_only_file_format_errors(tmp_path_factory, doc, io.read_splinepy, io.read_any)


@FUZZ
@given(data=_mutated([s.decode() for s in GEOMDL_SEEDS + SPLINEPY_SEEDS], JSON_PIECES))
def test_peer_readers_on_mutated_text(tmp_path_factory, data):
    _read_only_file_format_errors(tmp_path_factory, data.encode("utf-8", "surrogatepass"), io.read_geomdl, io.read_splinepy, io.read_any)


# ----- the loader: truncated and bit-flipped files ------------------------------------------


@st.composite
def _damaged(draw, seeds):
    data = bytearray(draw(st.sampled_from(seeds)))
    if draw(st.booleans()):
        del data[draw(st.integers(0, len(data))):]
    for _ in range(draw(st.integers(0 if len(data) else 0, 4))):
        if not data:
            break
        i = draw(st.integers(0, len(data) - 1))
        data[i] ^= 1 << draw(st.integers(0, 7))
    return bytes(data)


@FUZZ
@given(data=_damaged(BSOLID_SEEDS))
def test_loader_on_truncated_and_bit_flipped_files(tmp_path_factory, data):
    _read_only_file_format_errors(tmp_path_factory, data, bsolid.load, bsolid.load_model, io.read_any)


@FUZZ
@given(data=_mutated_doc(BSOLID_SEEDS))
def test_loader_on_mutated_documents(tmp_path_factory, data):
    _read_only_file_format_errors(tmp_path_factory, data, bsolid.load_model, io.read_any)


@pytest.mark.parametrize("kind", ["wl", "geomdl", "splinepy", "bsolid"])
def test_the_corpora_stay_small(kind):
    # seeds, not fixtures: a few kilobytes each
    for f in (CORPUS / kind).iterdir():
        assert os.path.getsize(f) < 16_000, f
