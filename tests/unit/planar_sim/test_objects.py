"""Object specs: parsing, masses, and clear errors for malformed input."""

from __future__ import annotations

import math

import pytest

from planar_sim.objects import PAPER_OBJECTS, ObjectSpec, paper_objects, parse_object
from tendon_model.errors import CrawlergripError, UnknownKeyError


def test_paper_objects_are_the_seven_of_the_paper():
    objs = paper_objects()
    assert [o.spec() for o in objs] == list(PAPER_OBJECTS)
    assert len(objs) == 7


@pytest.mark.parametrize(
    "spec, mass",
    [
        # area * depth * density with depth 0.1 m and 500 kg/m^3 (paper objects)
        ("box:50x10", 0.050 * 0.010 * 0.1 * 500),
        ("box:150x30", 0.150 * 0.030 * 0.1 * 500),
        ("cyl:80", math.pi * 0.040**2 * 0.1 * 500),
        ("poly:0,0;20,0;0,10", 0.5 * 0.020 * 0.010 * 0.1 * 500),
    ],
)
def test_mass_is_area_depth_density(spec, mass):
    assert parse_object(spec).mass == pytest.approx(mass, rel=1e-12)


def test_custom_density_depth_friction():
    o = parse_object("box:40x20", density=800.0, depth=0.05, friction=0.7)
    assert o.mass == pytest.approx(0.04 * 0.02 * 0.05 * 800)
    assert o.friction == 0.7


def test_rest_and_top_heights():
    assert parse_object("box:50x10").rest_height() == pytest.approx(0.005)
    assert parse_object("cyl:20").top_height() == pytest.approx(0.020)
    tri = parse_object("poly:0,0;30,0;0,30")
    assert tri.top_height() == pytest.approx(0.030)
    assert min(y for _, y in tri.outline()) + tri.rest_height() == pytest.approx(0.0)


@pytest.mark.parametrize(
    "bad, words",
    [
        ("box:50", "WxT"),
        ("box:axb", "not a number"),
        ("box:-5x10", "> 0"),
        ("cyl:", "not a number"),
        ("cyl:0", "> 0"),
        ("poly:0,0;1,1", "at least 3"),
        ("poly:0,0;0,10;10,0", "clockwise"),
        ("poly:0,0;10,0;10,10;5,2;0,10", "convex"),
        ("poly:0,0;10;0,10", "x,y"),
        ("box50x10", "must look like"),
    ],
)
def test_malformed_specs_say_why(bad, words):
    with pytest.raises(CrawlergripError, match=words):
        parse_object(bad)


def test_unknown_kind_lists_valid_ones():
    with pytest.raises(UnknownKeyError) as e:
        parse_object("sphere:10")
    for k in ("box", "cyl", "poly"):
        assert k in str(e.value)


def test_spec_round_trip():
    for s in [*PAPER_OBJECTS, "poly:0,0;20,0;10,15"]:
        o = parse_object(s)
        assert parse_object(o.spec()) == ObjectSpec(**{**o.__dict__, "name": o.spec()})


@pytest.mark.parametrize(
    "bad, words",
    [
        ("box:0.001x0.001", "box width 0.001 mm is outside the bounds 1 mm <= size <= 1000 mm"),
        ("box:50x0.5", "box thickness 0.5 mm .* 1 mm <= size"),
        ("box:1500x10", "box width 1500 mm .* size <= 1000 mm"),
        ("cyl:0.2", "cylinder diameter 0.2 mm .* 1 mm <= size"),
        ("cyl:1001", "cylinder diameter 1001 mm .* size <= 1000 mm"),
        ("poly:0,0;2000,0;0,10", "polygon x extent 2000 mm .* size <= 1000 mm"),
        ("poly:0,0;20,0;0,0.5", "polygon y extent 0.5 mm .* 1 mm <= size"),
    ],
)
def test_degenerate_sizes_are_refused_naming_the_bound(bad, words):
    with pytest.raises(CrawlergripError, match=words):
        parse_object(bad)


def test_sizes_on_the_bounds_are_accepted():
    assert parse_object("cyl:1").width == pytest.approx(1e-3)
    assert parse_object("box:1000x1").width == pytest.approx(1.0)
    with pytest.raises(CrawlergripError, match="1 mm <= size"):
        ObjectSpec("box", 0.0005, 0.01)  # the bound holds for specs built directly, too


@pytest.mark.parametrize("spec", ["box:50x10", "cyl:20", "poly:-20,0;20,0;0,30"])
def test_dict_round_trip(spec):
    import json

    o = parse_object(spec, density=800.0, friction=0.7)
    back = ObjectSpec.from_dict(json.loads(json.dumps(o.to_dict())))
    assert back == o
