"""Bounds on every design constant, duplicate JSON keys, strings and bools (issue 27, items 12, 14)."""

from __future__ import annotations

import json
import math
import re

import pytest

from planar_sim.objects import ObjectSpec
from tendon_model.design import DESIGN_SPACE, UPPER_BOUNDS, GripperDesign, load_design
from tendon_model.errors import ArgumentError, CrawlergripError, DesignError, InputFileError

PAPER = GripperDesign.paper_optimum()
TABLE_I_MM = dict(l_D=74, l_P=92, l_M=80, r_I=7, R_I=8, R_M=20, k_s=3.1, T_pt=24)


@pytest.mark.parametrize("name, hi, unit, why", UPPER_BOUNDS, ids=[b[0] for b in UPPER_BOUNDS])
def test_each_upper_bound_refuses_above_and_names_itself(name, hi, unit, why):
    d = PAPER.replace(R_I=0.05, R_M=0.05)  # room for a thick tendon (delta)
    d.replace(**{name: hi})  # the bound itself is allowed
    bound = re.escape(f"{name} <= {hi:g} {unit} (")
    with pytest.raises(DesignError, match=rf"{name}.* violates {bound}") as e:
        d.replace(**{name: hi * 1.01})
    assert why in str(e.value)


def test_every_default_is_far_inside_its_bound():
    for name, hi, _, _ in UPPER_BOUNDS:
        assert getattr(PAPER, name) <= hi / 5, name
    for name, hi in zip(DESIGN_SPACE.names, DESIGN_SPACE.upper, strict=True):
        bound = dict((b[0], b[1]) for b in UPPER_BOUNDS).get(name)
        assert bound is None or hi <= bound / 5, name


@pytest.mark.parametrize("field, value", [("T_max", 1e308), ("K", 1e300), ("k_e", 1e9), ("K_damp", 1e6)])
def test_the_issues_values_are_refused(field, value):
    with pytest.raises(DesignError, match=field):
        PAPER.replace(**{field: value})


def test_a_design_file_with_a_huge_T_max_is_refused(tmp_path):
    p = tmp_path / "d.toml"
    p.write_text("\n".join(f"{k} = {v}" for k, v in {**TABLE_I_MM, "T_max": 1e308}.items()) + "\n")
    with pytest.raises(DesignError, match="T_max <= 10000 N"):
        load_design(p)


def test_duplicate_keys_in_a_json_design_file_are_refused(tmp_path):
    p = tmp_path / "d.json"
    body = json.dumps(TABLE_I_MM)[:-1] + ', "l_D": 60}'
    p.write_text(body)
    with pytest.raises(InputFileError, match=r"d.json: must not repeat a key \('l_D' twice"):
        load_design(p)
    p.write_text(json.dumps({"units": "mm", "design": TABLE_I_MM})[:-1] + ', "units": "SI"}')
    with pytest.raises(InputFileError, match="'units' twice"):
        load_design(p)


def test_a_json_design_file_with_a_byte_order_mark_is_read(tmp_path):
    p = tmp_path / "d.json"
    p.write_bytes(b"\xef\xbb\xbf" + json.dumps(TABLE_I_MM).encode())
    assert load_design(p) == GripperDesign.from_mm(**TABLE_I_MM)


@pytest.mark.parametrize("value", ["74", b"74", True])
def test_from_mm_refuses_strings_and_bools(value):
    with pytest.raises(DesignError, match="l_D.*must be a real number"):
        GripperDesign.from_mm(**{**TABLE_I_MM, "l_D": value})


@pytest.mark.parametrize("field", ["l_D", "T_max", "k_e"])
def test_gripper_design_refuses_strings(field):
    with pytest.raises(DesignError, match=f"{field}=.* must be a real number, not a string"):
        PAPER.replace(**{field: "0.05"})


@pytest.mark.parametrize(
    "args, kwargs, field",
    [
        (("box", True, True), {}, "width"),
        (("box", 0.05, False), {}, "thickness"),
        (("box", 0.05, 0.01), {"friction": "high"}, "friction"),
        (("box", 0.05, 0.01), {"friction": None}, "friction"),
        (("box", 0.05, 0.01), {"density": "500"}, "density"),
    ],
)
def test_object_spec_refuses_bools_and_non_numbers_naming_the_field(args, kwargs, field):
    with pytest.raises(CrawlergripError, match=f"object {field}=.* must be a real number"):
        ObjectSpec(*args, **kwargs)


def test_object_spec_still_takes_ints_and_floats():
    assert ObjectSpec("box", 0.05, 0.01, friction=1).friction == 1
    with pytest.raises(CrawlergripError, match="friction=nan must be a finite number >= 0"):
        ObjectSpec("box", 0.05, 0.01, friction=math.nan)


@pytest.mark.parametrize("n", [-1, 0, 2.5, True, "3"])
def test_sample_refuses_a_bad_count_by_name(n):
    with pytest.raises(ArgumentError, match=r"^n=.* must be an integer >= 1"):
        DESIGN_SPACE.sample(n)


def test_sample_still_draws():
    assert DESIGN_SPACE.sample(3, seed=0).shape == (3, 8)
