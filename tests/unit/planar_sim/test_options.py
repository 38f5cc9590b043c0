"""The opt-in protocol switches ``belt_tip_tangential`` and ``palm_feedback_until_contact``.

Off by default and then without any effect (same fingerprint, same protocol dict); on, validated,
deterministic, and each changes a trial in the way its docstring says.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from planar_sim.protocol import TrialProtocol
from planar_sim.trial import run_trial
from planar_sim.world import tip_surface_velocity as _tip_surface_velocity
from tendon_model.errors import ProtocolError

OPTIONS = ("belt_tip_tangential", "palm_feedback_until_contact")


@pytest.mark.parametrize("name", OPTIONS)
@pytest.mark.parametrize("value", [1, 0, "yes", None, np.bool_(True)])
def test_option_must_be_a_bool(name, value):
    with pytest.raises(ProtocolError) as e:
        TrialProtocol(**{name: value})
    assert e.value.field == name
    assert "bool" in str(e.value)


@pytest.mark.parametrize("name", OPTIONS)
def test_option_is_recorded_and_round_trips(name):
    off = TrialProtocol()
    on = TrialProtocol(**{name: True})
    assert off.to_dict()[name] is False
    assert on.to_dict()[name] is True
    assert TrialProtocol.from_dict(on.to_dict()) == on
    assert TrialProtocol.from_dict(off.to_dict()) == off
    assert off.replace(**{name: True}) == on


def test_explicit_off_is_the_default_trial():
    explicit = TrialProtocol(belt_tip_tangential=False, palm_feedback_until_contact=False)
    a = run_trial("paper", "box:50x10", TrialProtocol(), seed=0, trace=True)
    b = run_trial("paper", "box:50x10", explicit, seed=0, trace=True)
    assert a.fingerprint() == b.fingerprint()


def test_options_on_are_deterministic():
    P = TrialProtocol(belt_tip_tangential=True, palm_feedback_until_contact=True)
    a = run_trial("paper", "box:50x10", P, seed=0, trace=True)
    b = run_trial("paper", "box:50x10", P, seed=0, trace=True)
    assert a.fingerprint() == b.fingerprint()
    assert a.protocol["belt_tip_tangential"] and a.protocol["palm_feedback_until_contact"]


def test_tangential_belt_changes_a_trial_where_the_tip_arc_holds_the_object():
    a = run_trial("paper", "box:50x10", seed=0, trace=True)
    b = run_trial("paper", "box:50x10", TrialProtocol(belt_tip_tangential=True), seed=0, trace=True)
    assert a.fingerprint() != b.fingerprint()
    n = min(a.traces["t"].size, b.traces["t"].size)
    # At the 0.3 defaults (20 iterations) the 50x10 box touches the belt's tip arc: the belt
    # coordinate's history differs by 0.53 mm in the measured trace (0.05 mm is far above round-off
    # and far below that). At 10 iterations the box did not reach the arc and the 20 mm cylinder
    # (0.17 mm) was the example; at 20 the cylinder's difference is 0.0006 mm.
    assert np.max(np.abs(a.traces["theta_c"][:n] - b.traces["theta_c"][:n])) > 5e-5


def _query_towards(ux: float, uy: float):
    """A stand-in for ``shape.point_query``: the object lies in direction (ux, uy) from the centre."""
    return lambda _p: SimpleNamespace(gradient=SimpleNamespace(x=-ux, y=-uy))


@pytest.mark.parametrize("alpha", [0.0, 1.5 * math.pi, 0.7])
def test_tip_surface_velocity_makes_the_arc_move_tangentially(alpha):
    # DP frame: x along the DP (unit e), y its inner side (unit n = e turned +90 deg). The belt body
    # moves at -v*e (towards the palm); the belt material at angle phi of the arc should move at
    # v*(-sin(phi), cos(phi)) in that frame. Only the part along the arc's tangent acts in friction,
    # so body + offset must have the tangential component v and the offset must be tangential.
    cd, sd = math.cos(alpha), math.sin(alpha)
    e = np.array([cd, sd])
    n = np.array([-sd, cd])
    v = 120.0
    for phi in np.linspace(-math.pi / 2, math.pi / 2, 7):
        u = math.cos(phi) * e + math.sin(phi) * n
        tangent = -math.sin(phi) * e + math.cos(phi) * n
        sv = np.array(_tip_surface_velocity(_query_towards(*u), 0.0, 0.0, cd, sd, v))
        material = -v * e + sv
        assert float(material @ tangent) == pytest.approx(v, rel=1e-12)
        assert float(sv @ u) == pytest.approx(0.0, abs=1e-9)
    # Where the arc meets the inner face (phi = 90 deg) nothing changes; on the flat face too.
    assert np.allclose(_tip_surface_velocity(_query_towards(*n), 0, 0, cd, sd, v), 0.0, atol=1e-12)
    assert np.allclose(_tip_surface_velocity(_query_towards(*(n - e)), 0, 0, cd, sd, v), 0.0, atol=1e-12)


def test_palm_holds_its_height_after_the_first_contact():
    # box:150x30, seed 0: by default the palm still rises by ~5 mm between 0.3 s and the lift (the
    # feedback keeps the lower tip up while the box is drawn in); with the option it stays put
    # from the first contact (0.16 s) on. On box:50x10 the palm has already stopped at the first
    # contact, so there the option changes nothing (see docs/simulation.md).
    a = run_trial("paper", "box:150x30", seed=0, trace=True)
    b = run_trial("paper", "box:150x30", TrialProtocol(palm_feedback_until_contact=True), seed=0, trace=True)
    assert a.fingerprint() != b.fingerprint()

    def palm_rise(r):
        t, y = r.traces["t"], r.traces["y_palm"]
        window = (t >= 0.3) & (t < r.closing_time)
        return float(np.ptp(y[window]))

    assert palm_rise(a) > 1e-3
    assert palm_rise(b) == 0.0
