"""Transmission friction in the model: the frictionless limit, the capstan closed form, the three backends."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from tendon_model import compiled as cm
from tendon_model import symbolic as sym
from tendon_model.design import DESIGN_SPACE, DesignBatch, GripperDesign, load_design, save_design
from tendon_model.errors import DesignError, UnknownKeyError
from tendon_model.kinematics import initial_pose

PAPER = GripperDesign.paper_optimum()


def random_states(n: int, seed: int = 7) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack(
        [
            rng.uniform(0, 2.4, n),
            rng.uniform(-0.4, 2.2, n),
            rng.uniform(0, 2.4, n),
            rng.uniform(-0.4, 2.2, n),
            rng.uniform(-0.03, 0.03, n),
        ]
    )


def random_batch(n: int = 8, seed: int = 3, **constants) -> DesignBatch:
    return DesignBatch.from_vectors(DESIGN_SPACE.sample(n, seed=seed), **constants)


@pytest.mark.parametrize("direction", ["closing", "releasing", 0.3])
def test_frictionless_limit_is_todays_eq1(direction):
    # The reference is today's eq. 1 (actuation_from_tensions); the tolerance is the 1e-12.
    db = random_batch(8)
    q = random_states(50)
    rng = np.random.default_rng(1)
    T_m, T_s = rng.uniform(0, 100, 50), rng.uniform(0, 100, 50)
    ref = cm.actuation_from_tensions(db, q, T_m, T_s)
    got = cm.actuation_friction(db, q, T_m, T_s, direction)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)


def test_no_sliding_means_no_friction():
    # sigma = 0 (the tendon does not slide) gives today's eq. 1 even with mu_t > 0.
    d = PAPER.replace(mu_t=0.3)
    q = random_states(20)
    np.testing.assert_allclose(
        cm.actuation_friction(d, q, 80.0, 30.0, 0.0), cm.actuation_from_tensions(d, q, 80.0, 30.0), atol=1e-12
    )


def test_casadi_and_scalar_carry_friction():
    d = PAPER.replace(mu_t=0.15, F_sl=2.0)
    p = cm.design_vector(d)
    f = cm.casadi_functions()
    m = cm.scalar_model(d)
    assert m.has_friction and m.F_sl == 2.0
    for q in random_states(10, seed=11):
        ref = cm.actuation_friction(d, q, 70.0, 25.0, "closing")
        ca = f["actuation_friction"](q, 70.0, 25.0, 1.0, p).full().ravel()
        np.testing.assert_allclose(ca, ref, rtol=1e-12, atol=1e-12)
        # Fast sliding towards the motor everywhere: tanh(u/V_EPS) -> 1 on every piece.
        # Joints at rest and the belt at 1 m/s = 50 V_EPS: tanh(50) rounds to 1.0 on every piece.
        dq = (0.0, 0.0, 0.0, 0.0)
        sc = m.actuation_friction(*q[:4], *dq, 1.0, 70.0, 25.0)
        np.testing.assert_allclose(sc[:5], ref, rtol=1e-12, atol=1e-12)


def test_scalar_frictionless_design_has_no_friction_call():
    m = cm.scalar_model(PAPER)
    assert not m.has_friction and m.actuation_friction is None


def test_scalar_friction_at_zero_mu_is_eq1():
    # A design with only slider friction: the friction-aware call must equal eq. 1 exactly.
    d = PAPER.replace(F_sl=1.0)
    m = cm.scalar_model(d)
    for q in random_states(10, seed=5):
        sc = m.actuation_friction(*q[:4], 0.3, -0.2, 0.1, 0.4, 0.01, 60.0, 20.0)
        ref = m.actuation(*q[:4], 60.0, 20.0)
        np.testing.assert_allclose(sc[:5], ref, rtol=0, atol=1e-12)
        assert sc[5] == 1.0 and sc[6] == 1.0


def test_single_capstan_closed_form_at_extension():
    # Every joint at 0 wraps nothing at the direct runs and IP pulleys; what is left are the fixed
    # turns of tendon_path and the MP pulleys' turn onto the palm's line (theta_ofs - pi/2 each):
    # motor side of the contact face: motor entry, DP1 reversal (pi), MP1 pulley, palm;
    # slider side: the crawler's tip turn (pi) and the MP2 pulley. Hand calculation of the capstan.
    mu = 0.2
    d = PAPER.replace(mu_t=mu)
    q = np.zeros(5)
    palm = d.theta_ofs - math.pi / 2
    a = cm.belt_factors(d, q, "closing")
    phi_m = math.pi + 3 * palm
    phi_s = math.pi + palm
    assert a[0] == pytest.approx(math.exp(-mu * phi_m), rel=1e-14)
    assert a[1] == pytest.approx(math.exp(mu * phi_s), rel=1e-14)
    r = cm.belt_factors(d, q, "releasing")
    assert r[0] == pytest.approx(math.exp(mu * phi_m), rel=1e-14)


def test_total_wrap_at_rest_by_hand():
    # Rest posture (theta_M = 0, theta_I = theta_ofs = 2*pi/3): each IP wraps theta_ofs twice
    # (direct run, extension pulley), each finger reverses once (pi: DP1, the crawler's tip), and the
    # palm's line meets each PP at extension at theta_ofs - pi/2 four times (two entries, two
    # pulley exits): 4*(2*pi/3) + 2*pi + 4*(pi/6) = 16.755 rad. An unloaded belt then carries
    # T_s = T_m*exp(-mu*phi): a_m/a_s = exp(-mu*phi) over the whole motor-to-slider path.
    d = PAPER.replace(mu_t=0.1)
    q0 = initial_pose(d)
    wraps = {
        pc.name: float(pc.wrap.subs(sym.P["theta_ofs"], d.theta_ofs))
        for pc in sym.tendon_path(tuple(sp.Float(v) for v in q0))
    }
    phi = 4 * d.theta_ofs + 2 * math.pi + 4 * (d.theta_ofs - math.pi / 2)
    assert sum(wraps.values()) == pytest.approx(phi, rel=1e-14)
    assert phi == pytest.approx(16.755, abs=5e-4)
    assert "crawler IP turn" not in wraps  # one reversal per finger
    a = cm.belt_factors(d, q0, "closing")
    assert a[0] / a[1] == pytest.approx(math.exp(-0.1 * phi), rel=1e-12)


@pytest.mark.parametrize("flexing", [True, False])
def test_pulley_wrap_follows_its_length(flexing):
    # A run wrapped on a joint-centred pulley has length const + r*wrap, so d(wrap)/d(theta) must
    # equal d(length)/d(theta) / r: a flexing pulley (length -r*theta) unwraps as the joint flexes.
    th, r, rest = sp.Symbol("th", real=True), sp.Symbol("r", positive=True), sp.pi / 6
    wrap = sym.pulley_run_wrap(th, flexing, rest if flexing else sp.S.Zero)
    dl = sp.diff(sym.pulley_run_length(r, th, flexing), th) / r
    for v in (0.1, 0.3):  # inside the range where the run stays on the pulley (< pi/6 when flexing)
        assert float(sp.diff(wrap, th).subs(th, v)) == pytest.approx(float(dl), abs=1e-15)


def test_each_finger_turns_through_pi():
    # Signed, a finger's turns are +theta_I (direct run), the reversal, -theta_I (extension pulley):
    # the tendon heads out along the PP and back along it, a net turn of pi, so one reversal of pi
    # per finger. Unsigned at the rest posture: 2*theta_ofs + pi on each finger, the crawler's
    # finger the same as finger 1.
    q0 = tuple(sp.Float(v) for v in initial_pose(PAPER))
    w = {pc.name: float(pc.wrap.subs(sym.P["theta_ofs"], PAPER.theta_ofs)) for pc in sym.tendon_path(q0)}
    f1 = w["MP1 direct"] + w["IP1 direct"] + w["DP1 reversal"] + w["IP1 pulley"]
    f2 = w["MP2 direct"] + w["IP2 direct"] + w["crawler tip turn"] + w["IP2 pulley"]
    assert f1 == pytest.approx(2 * PAPER.theta_ofs + math.pi, rel=1e-14)
    assert f2 == pytest.approx(f1, rel=1e-14)


def test_single_pulley_torque_closed_form():
    # MP1 flexed by theta alone: its direct run acts with T_m*exp(-mu*(pi/6 + theta/2)) (after the
    # motor entry, half its wrap), its pulley run with
    # T_m*exp(-mu*(pi/6 + theta + pi + |pi/6 - theta|/2)) (after the entry, the direct run, the IP at
    # 0 and the DP1 reversal; half its own wrap). Torque = arm * tension, by hand.
    mu, th, T = 0.1, 0.8, 50.0
    d = PAPER.replace(mu_t=mu)
    e = d.theta_ofs - math.pi / 2
    q = np.array([th, 0.0, 0.0, 0.0, 0.0])
    tau = cm.actuation_friction(d, q, T, 0.0, "closing")
    arm = d.R_M * math.sqrt(1 + math.sin(th))
    hand = arm * T * math.exp(-mu * (e + th / 2)) + d.r_M * T * math.exp(
        -mu * (e + th + math.pi + abs(e - th) / 2)
    )
    assert tau[0] == pytest.approx(hand, rel=1e-12)


def test_friction_lowers_every_motor_side_torque_when_closing():
    q = random_states(40, seed=2)
    q[:, 1] = np.abs(q[:, 1]) + 0.2  # IPs flexed so the direct arms dominate
    lo = cm.actuation_friction(PAPER.replace(mu_t=0.1), q, 100.0, 0.0, "closing")
    hi = cm.actuation_friction(PAPER, q, 100.0, 0.0, "closing")
    assert np.all(lo[:, [0, 2]] < hi[:, [0, 2]])


@pytest.mark.slow  # over 10 s
def test_wraps_derived_from_routing_points():
    assert sym.verify_wraps() == {"at_A": True, "at_B": True}
    # The path's lengths are the ones eq. 1 is derived from.
    assert sym.verify_actuation()["eq1"]


def test_friction_fields_validate_and_round_trip(tmp_path):
    d = PAPER.replace(mu_t=0.12, F_sl=3.5, tau_f=0.01)
    for suffix in (".toml", ".json"):
        p = tmp_path / f"d{suffix}"
        save_design(d, p)
        back = load_design(p)
        assert (back.mu_t, back.F_sl, back.tau_f) == (0.12, 3.5, 0.01)
        assert back.has_friction
    assert not PAPER.has_friction
    with pytest.raises(DesignError, match="mu_t"):
        PAPER.replace(mu_t=-0.1)
    with pytest.raises(DesignError, match="F_sl"):
        PAPER.replace(F_sl=-1.0)
    with pytest.raises(DesignError, match="mu_t <= 2"):
        PAPER.replace(mu_t=3.0)
    with pytest.raises(UnknownKeyError):
        cm.actuation_friction(PAPER, np.zeros(5), 1.0, 1.0, "sideways")
