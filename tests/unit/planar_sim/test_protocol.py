"""TrialProtocol: defaults of the SPEC, validation naming the field and bound."""

from __future__ import annotations

import pytest

from planar_sim.protocol import TrialProtocol
from tendon_model.errors import ProtocolError, UnknownKeyError


def test_defaults_are_the_spec_values():
    p = TrialProtocol()
    assert (p.tip_clearance, p.ramp_time, p.hold_max) == (1e-3, 1.0, 0.5)
    assert (p.lift_speed, p.lift_cap, p.disturbance_period) == (0.5, 3.0, 0.1)
    assert (p.c_F, p.c_tau) == (40.0, 1.0)
    assert (p.friction_belt, p.friction_finger, p.friction_ground) == (1.0, 0.5, 0.5)
    assert 10 <= p.iterations <= 20


def test_solver_defaults_are_the_converged_ones():
    """The defaults chosen on bench/results/convergence.md (docs/simulation.md, "Solver settings")."""
    p = TrialProtocol()
    assert (p.dt, p.substeps, p.iterations, p.contact_correction) == (5e-4, 2, 20, 0.00158)
    assert p.physics_dt == 2.5e-4
    # checks and trace samples every 10 ms, as with the old 1 ms step
    assert p.check_every * p.dt == pytest.approx(0.01) and p.trace_every * p.dt == pytest.approx(0.01)


def test_reference_is_a_quarter_step_with_five_times_the_iterations_and_the_same_rate():
    p = TrialProtocol()
    r = p.reference()
    assert r.dt == p.dt / 4 and r.substeps == p.substeps and r.iterations == 5 * p.iterations
    # the same fraction removed per second: (1 - c_ref)^(4 steps) = 1 - c
    assert (1 - r.contact_correction) ** 4 == pytest.approx(1 - p.contact_correction, rel=1e-12)
    assert (1 - r.joint_correction) ** 4 == pytest.approx(1 - p.joint_correction, rel=1e-12)
    assert r.check_every * r.dt == pytest.approx(p.check_every * p.dt)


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
    with pytest.raises(ProtocolError, match=bound) as e:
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
