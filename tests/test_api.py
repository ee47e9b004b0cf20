"""The 1.0 API conventions of docs/api.md, one test per rule: directions as
keywords (tests/test_refine.py has the geometry), named results, shapes that
return splines and are full by default, paths first, one return type for
load, immutable values, arrays of basis indices."""

import dataclasses
import inspect
import math

import numpy as np
import pytest

import bsolid
from bsolid import io, plot, shapes


def test_invert_and_quadrature_return_named_records():
    t = shapes.torus()
    found = t.invert(t(0.25, 0.5, 0.75))
    assert type(found).__name__ == "Inversion" and found._fields == ("params", "converged", "distance")
    assert repr(found).startswith("Inversion(params=array(")
    params, converged, distance = found  # still unpacks
    assert bool(converged) and distance <= 1e-12 and np.allclose(params, [0.25, 0.5, 0.75], atol=1e-12)
    rule = shapes.box(size=(1, 2, 3)).quadrature()
    assert rule._fields == ("params", "points", "weights")
    assert rule.params.shape == rule.points.shape and rule.weights.shape == (len(rule.points),)
    assert math.isclose(rule.weights.sum(), 6.0, rel_tol=1e-14)


SHAPES = {
    "box": lambda: shapes.box(),
    "cylinder": lambda: shapes.cylinder(),
    "sphere": lambda: shapes.sphere(),
    "torus": lambda: shapes.torus(),
    "helix": lambda: shapes.helix(tolerance=1e-3),
    "extrude": lambda: shapes.extrude(shapes.box().iso(w=0.0)),
    "revolve": lambda: shapes.revolve(shapes.box().translate([1, 0, 0]).iso(v=0.0), angle=1.0),
    "ruled": lambda: shapes.ruled(shapes.box().iso(w=0.0), shapes.box().iso(w=1.0)),
    "loft": lambda: shapes.loft([shapes.box().iso(w=0.0), shapes.box().iso(w=1.0)]),
}


@pytest.mark.parametrize("name", SHAPES)
def test_every_shape_returns_a_spline(name):
    assert isinstance(SHAPES[name](), bsolid.BSplineSolid)


def test_shapes_are_full_by_default_and_hollow_by_an_inner_radius():
    # volumes of the full shapes, then of the hollow ones (closed forms)
    assert math.isclose(shapes.cylinder().volume(), math.pi * 2**2 * 2, rel_tol=1e-13)
    assert math.isclose(shapes.sphere().volume(), 4 / 3 * math.pi, rel_tol=1e-13)
    assert math.isclose(shapes.torus().volume(), 2 * math.pi**2 * 2 * 1, rel_tol=1e-13)
    assert math.isclose(shapes.cylinder(2.0, inner_radius=1.0).volume(), math.pi * 3 * 2, rel_tol=1e-13)
    assert math.isclose(shapes.sphere(1.0, inner_radius=0.5).volume(), 4 / 3 * math.pi * (1 - 0.125), rel_tol=1e-13)
    assert math.isclose(shapes.torus(2.0, 1.0, inner_tube_radius=0.5).volume(), 2 * math.pi**2 * 2 * 0.75, rel_tol=1e-13)
    fit = shapes.helix_fit(tolerance=1e-3)
    assert fit._fields == ("solid", "deviation") and fit.deviation <= 1e-3
    assert fit.solid == shapes.helix(tolerance=1e-3)


def test_shape_signatures_name_the_radii_alike_and_take_the_rest_by_keyword():
    sig = {name: inspect.signature(getattr(shapes, name)).parameters for name in ("cylinder", "sphere", "torus", "helix", "helix_fit")}
    positional = {name: [p for p, v in ps.items() if v.kind is inspect.Parameter.POSITIONAL_OR_KEYWORD] for name, ps in sig.items()}
    assert positional == {"cylinder": ["radius"], "sphere": ["radius"], "torus": ["radius", "tube_radius"],
                          "helix": ["radius", "tube_radius"], "helix_fit": ["radius", "tube_radius"]}
    for name, ps in sig.items():
        inner = [p for p in ps if p.startswith("inner_")]
        assert inner in (["inner_radius"], ["inner_tube_radius"]) and ps[inner[0]].default == 0.0, name
    with pytest.raises(TypeError):
        shapes.cylinder(2.0, 2.0, 1.0)  # the 0.1 order (radius, height, inner_radius) fails loudly


def test_paths_come_first(tmp_path):
    box = shapes.box()
    with pytest.raises(TypeError, match=r"export_mesh\(\) takes the path first: export_mesh\(path, obj\)"):
        io.export_mesh(box, str(tmp_path / "x.stl"))
    with pytest.raises(TypeError, match=r"save\(\) takes the path first"):
        bsolid.save(box, str(tmp_path / "x.json"))
    assert not list(tmp_path.iterdir())
    io.export_mesh(tmp_path / "x.stl", box)
    bsolid.save(tmp_path / "x.json", box)
    assert bsolid.load(tmp_path / "x.json") == box


def test_load_returns_one_spline_and_load_model_the_model(tmp_path):
    bsolid.save(tmp_path / "one.json", shapes.box())
    assert isinstance(bsolid.load(tmp_path / "one.json"), bsolid.BSplineSolid)
    bsolid.save(tmp_path / "two.json", {"a": shapes.box(), "b": shapes.torus()})
    with pytest.raises(bsolid.FileFormatError, match=r"two\.json: holds 2 splines"):
        bsolid.load(tmp_path / "two.json")
    model = bsolid.load_model(tmp_path / "two.json")
    assert isinstance(model, io.Model) and [e.name for e in model] == ["a", "b"] and model.splines[1] == shapes.torus()
    one = bsolid.load_model(tmp_path / "one.json")
    assert isinstance(one, io.Model) and len(one) == 1


def test_value_objects_are_immutable():
    s = shapes.box()
    empty = plot.Scene()
    scene = empty.add(s)
    assert empty.items == () and len(scene.items) == 1 and scene is not empty
    for obj, attr in [(scene, "boxed"), (plot.Lattice(s), "linewidth"), (plot.Points([[0, 0, 0]]), "pointsize"),
                      (plot.Lines([[0, 0, 0], [1, 1, 1]]), "linewidth"), (s, "degree")]:
        with pytest.raises(AttributeError):
            setattr(obj, attr, 1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        plot.Style().color = "red"
    m = s.mesh(plot_points=3)
    for attr in ("points", "cells", "point_data"):
        with pytest.raises(AttributeError):
            setattr(m, attr, None)
    with pytest.raises(TypeError):
        m.point_data["det_J"] = None
    with pytest.raises(ValueError, match="read-only"):
        m.point_data["det_J"][0] = 0.0
    with pytest.raises(ValueError, match="read-only"):
        m.points[0, 0] = 0.0
    lat = plot.Lattice(s)
    with pytest.raises(ValueError, match="read-only"):
        lat.points[0, 0, 0, 0] = 9.0
    assert lat.styled(linewidth=1.0).linewidth == 1.0 and lat.linewidth == 2.0
    e = io.Entry("a", s, {"k": [1]})
    with pytest.raises(TypeError):
        e.metadata["k"] = 2
    meta = {"k": [1]}
    e = io.Entry("a", s, meta)
    meta["k"].append(2)  # the entry holds a copy
    assert e.metadata["k"] == [1]


def test_one_name_for_line_width_and_point_size():
    assert plot.Lines([[0, 0], [1, 1]], linewidth=3).linewidth == 3
    assert plot.Points([[0, 0, 0]], pointsize=7).pointsize == 7
    with pytest.raises(TypeError):
        plot.Lines([[0, 0], [1, 1]], width=3)


def test_basis_takes_an_array_of_indices():
    U = [0, 0, 0, 1, 2, 3, 3, 3]
    t = np.linspace(0, 3, 13)
    many = bsolid.basis(2, U, [0, 1, 2, 3, 4], t)
    assert many.shape == (5, 13)
    for i in range(5):
        np.testing.assert_array_equal(many[i], bsolid.basis(2, U, i, t))
    np.testing.assert_allclose(many.sum(axis=0), 1.0, rtol=0, atol=1e-15)
    assert bsolid.basis(2, U, np.array([[0, 1], [2, 3]]), 0.5).shape == (2, 2)
    with pytest.raises(TypeError, match=r"index\[1\]"):
        bsolid.basis(2, U, [0, "x"], 0.5)
