"""TrialProtocol: defaults of the SPEC, validation naming the field and bound."""

from __future__ import annotations

import pytest

from planar_sim.protocol import TrialProtocol
from tendon_model.errors import DesignError, UnknownKeyError


def test_defaults_are_the_spec_values():
    p = TrialProtocol()
    assert (p.dt, p.tip_clearance, p.ramp_time, p.hold_max) == (1e-3, 1e-3, 1.0, 0.5)
    assert (p.lift_speed, p.lift_cap, p.disturbance_period) == (0.5, 3.0, 0.1)
    assert (p.c_F, p.c_tau) == (40.0, 1.0)
    assert (p.friction_belt, p.friction_finger, p.friction_ground) == (1.0, 0.5, 0.5)
    assert 10 <= p.iterations <= 20


@pytest.mark.parametrize(
    "field, value, bound",
    [
        ("dt", 0.0, "dt"),
        ("dt", 0.1, "5e-3"),
        ("iterations", 0, "iterations"),
        ("lift_speed", -1.0, "> 0"),
        ("c_F", float("nan"), "finite"),
        ("iterations", 2.5, "int"),
        ("gravity", 1, "bool"),
        ("fixed_tension", -3.0, "tension"),
        ("hold_margin", 0.1, "fall_margin >= hold_margin"),
    ],
)
def test_bad_values_name_field_and_bound(field, value, bound):
    with pytest.raises(DesignError, match=bound) as e:
        TrialProtocol(**{field: value})
    assert e.value.field in (field, "fall_margin")


def test_unknown_disturbance_and_fields_raise():
    with pytest.raises(UnknownKeyError, match="proportional"):
        TrialProtocol(disturbance="gusty")
    with pytest.raises(UnknownKeyError, match="dt"):
        TrialProtocol().replace(time_step=1e-3)
    with pytest.raises(UnknownKeyError):
        TrialProtocol.from_dict({"nope": 1})


def test_dict_round_trip():
    p = TrialProtocol(lift=False, fixed_tension=30.0)
    assert TrialProtocol.from_dict(p.to_dict()) == p
