"""Object polygons are simple, weigh what Pymunk collides with, and fit the open hand."""

from __future__ import annotations

import math

import pymunk
import pytest

from planar_sim.objects import ObjectSpec, check_fits, parse_object
from tendon_model.design import GripperDesign
from tendon_model.errors import CrawlergripError
from tendon_model.kinematics import aperture, initial_pose


def _poly(points) -> str:
    return "poly:" + ";".join(f"{x:.6g},{y:.6g}" for x, y in points)


def _pentagram(r=20.0):
    return [
        (r * math.cos(math.pi / 2 + 4 * math.pi * k / 5), r * math.sin(math.pi / 2 + 4 * math.pi * k / 5))
        for k in range(5)
    ]


@pytest.mark.parametrize(
    "spec, words",
    [
        (_poly(_pentagram()), "cross"),  # a pentagram: every turn the same way, but self-intersecting
        ("poly:0,0;10,0;10,10;0,10;0,0;10,0;10,10;0,10", "repeats vertex 0"),  # a square wound twice
        ("poly:0,0;10,0;0,10;10,10", "cross"),  # a bow tie
        ("poly:0,0;0,0;0,0", "repeats"),  # fewer than 3 distinct points
        ("poly:0,0;10,0;10,0;0,10", "repeats"),
        ("poly:0,0;1,0;1,1", r"below 1 mm\^2"),  # 0.5 mm^2: near-zero area
    ],
)
def test_non_simple_or_degenerate_polygons_are_refused(spec, words):
    with pytest.raises(CrawlergripError, match=words) as e:
        parse_object(spec)
    assert "\n" not in str(e.value)


def test_specs_built_directly_are_checked_too():
    star = tuple((x * 1e-3, y * 1e-3) for x, y in _pentagram())
    with pytest.raises(CrawlergripError, match="cross"):
        ObjectSpec("poly", 0.04, 0.04, star)


@pytest.mark.parametrize("spec", ["poly:0,0;20,0;10,15", "poly:-20,0;20,0;25,10;0,30;-25,10", "box:50x10"])
def test_mass_is_that_of_the_shape_pymunk_collides_with(spec):
    o = parse_object(spec)
    shape = pymunk.Poly(None, o.outline())  # what planar_sim.world builds (a box's outline is its rectangle)
    assert o.area == pytest.approx(shape.area, rel=1e-12)
    assert o.mass == pytest.approx(shape.area * o.depth * o.density, rel=1e-12)


def test_object_wider_than_the_open_hand_names_both_widths():
    d = GripperDesign.paper_optimum()
    gap = float(aperture(d, initial_pose(d)))
    with pytest.raises(
        CrawlergripError, match=r"box:500x10 is 500 mm wide, wider than the open hand \(223\.3 mm"
    ):
        check_fits(d, "box:500x10")
    assert 0.2 < gap < 0.25
    for ok in ("box:150x30", "cyl:80", "poly:0,0;20,0;10,15"):
        assert check_fits(d, ok).name == ok
    with pytest.raises(CrawlergripError, match="cyl:230 is 230 mm wide"):
        check_fits(d, "cyl:230")
