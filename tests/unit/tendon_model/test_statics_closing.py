"""Free closing: limits, symmetry, torque balance, onset tensions, finger contact."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tendon_model import compiled, kinematics
from tendon_model.design import GripperDesign
from tendon_model.statics import free_closing, parallel_grasp, parallel_path
from tendon_model.statics._model import as_paired, springs

PAPER = GripperDesign.paper_optimum()
# A design whose stopper releases early (large effective IP arm, weak MP arm).
CURLING = GripperDesign.paper_optimum(R_I=0.012, r_I=0.004, R_M=0.010)


def test_springs_match_compiled_passive_off_the_stopper():
    # Off the stopper (phi > 0) the compiled passive torques are the spring branch.
    db, _ = as_paired(PAPER)
    rng = np.random.default_rng(0)
    q = np.zeros((1, 20, 5))
    q[..., 0] = rng.uniform(0, 2, 20)
    q[..., 1] = PAPER.theta_ofs - q[..., 0] + rng.uniform(0.01, 1.0, 20)
    q[..., 2] = rng.uniform(0, 2, 20)
    q[..., 3] = PAPER.theta_ofs - q[..., 2] + rng.uniform(0.01, 1.0, 20)
    np.testing.assert_allclose(springs(db, q), compiled.passive_torques(db, q), atol=1e-12)


def test_zero_tension_is_the_initial_pose_with_both_stops_loaded():
    r = free_closing(PAPER, [0.0])
    np.testing.assert_allclose(r.q[0, :4], [0, PAPER.theta_ofs, 0, PAPER.theta_ofs], atol=1e-12)
    # Preloaded springs: IP balance lambda_s = k_e*theta_e_ofs;
    # MP balance lambda_M + lambda_s = 2*k_e*theta_e_ofs.
    ref = PAPER.k_e * PAPER.theta_e_ofs
    np.testing.assert_allclose(r.lambda_stopper[0], [ref, ref], rtol=1e-12)
    np.testing.assert_allclose(r.lambda_mp[0], [ref, ref], rtol=1e-12)
    assert r.phase[0] == "stops"
    assert r.mode[0] == "a"


def test_free_crawler_gives_identical_fingers_and_ts_equals_tm():
    T = np.linspace(0, 100, 41)
    for d in (PAPER, CURLING.replace()):
        r = free_closing(d, T if d is PAPER else T[:12])
        assert r.converged.all()
        np.testing.assert_allclose(r.q[:, 0:2], r.q[:, 2:4], atol=1e-9)
        np.testing.assert_allclose(r.T_s, r.T_m, atol=1e-8)


def test_torque_balance_at_every_equilibrium():
    # Independent residual: tendon torques (compiled) + springs + multipliers along the
    # constraint gradients, written out here rather than taken from the solver.
    T = np.array([0.5, 1.0, 2.0, 4.0, 6.0, 20.0, 60.0, 100.0])
    r = free_closing(PAPER, T)
    db, _ = as_paired(PAPER)
    q = r.q[None]
    tau = compiled.actuation_from_tensions(db, q, T[None], T[None])[0, :, :4] + springs(db, q)[0]
    s_end = PAPER.l_D - PAPER.tip_radius
    J1 = kinematics.contact_jacobian(PAPER, r.q, 1, "D", s_end)
    J2 = kinematics.contact_jacobian(PAPER, r.q, 2, "D", s_end)
    f = r.finger_contact_force
    lm, ls = r.lambda_mp, r.lambda_stopper
    res = tau.copy()
    res[:, 0] += lm[:, 0] + ls[:, 0] + f * J1[:, 0, 0]
    res[:, 1] += ls[:, 0] + f * J1[:, 0, 1]
    res[:, 2] += lm[:, 1] + ls[:, 1] - f * J2[:, 0, 0]
    res[:, 3] += ls[:, 1] - f * J2[:, 0, 1]
    assert np.abs(res).max() < 1e-8
    assert (lm >= -1e-12).all() and (ls >= -1e-12).all() and (f >= -1e-12).all()


def test_closing_onset_tension_matches_hand_formula():
    # At theta_M = 0 on the stopper the MP leaves its stop when
    # (R_M + r_M - (R_I*sqrt(1 + sin theta_ofs) - r_I)) * T = k_e*theta_e_ofs (SPEC eq. 1, 7-10).
    d = PAPER
    arm = d.R_M + d.r_M - (d.R_I * math.sqrt(1 + math.sin(d.theta_ofs)) - d.r_I)
    T0 = d.k_e * d.theta_e_ofs / arm
    p = parallel_path(d)
    assert p.closing_onset_tension[0] == pytest.approx(T0, rel=1e-12)
    r = free_closing(d, [0.99 * T0, 1.01 * T0])
    assert r.q[0, 0] == 0.0 and r.q[1, 0] > 1e-3


def test_aperture_first_grows_then_fingers_meet_and_tips_drop():
    d = PAPER
    r = free_closing(d, np.linspace(1.5, 4.0, 30))
    rest = d.l_M + 2 * d.l_P * math.cos(d.theta_ofs - math.pi / 2) - d.link_thickness
    widest = d.l_M + 2 * d.l_P - d.link_thickness
    assert r.aperture.max() > rest + 1e-3
    assert r.aperture.max() <= widest + 1e-9
    hi = free_closing(d, [100.0])
    assert hi.phase[0] == "fingers_met"
    assert hi.aperture[0] == pytest.approx(0.0, abs=1e-9)
    assert (hi.fingertip_height[0] < 0).all()  # the tips dropped below the ground: the palm must lift
    assert hi.palm_lift[0] > 0.1


def test_finger_contact_force_equals_parallel_grasp_at_zero_width():
    # Two code paths: the active-set solver (DPs pressed together at the tips) and the
    # closed-form parallel grasp; a vertical DP transmits the same force wherever touched.
    for T in (30.0, 100.0):
        fc = free_closing(PAPER, [T]).finger_contact_force[0]
        pg = parallel_grasp(PAPER, 1e-7, T).force
        assert fc == pytest.approx(float(pg), rel=1e-5)


def test_stopper_release_then_curling_converges_with_continuation():
    p = parallel_path(CURLING)
    T_rel = float(p.ip_flexion_onset_tension[0])
    assert np.isfinite(T_rel)
    r = free_closing(CURLING, [0.9 * T_rel, 1.5 * T_rel, 15.0])
    assert r.converged.all()
    assert r.lambda_stopper[0].min() > 0
    phi = r.q[1:, 0] + r.q[1:, 1] - CURLING.theta_ofs
    assert (phi > 1e-3).all()


def test_bad_tension_raises_clearly():
    with pytest.raises(ValueError, match="T_m"):
        free_closing(PAPER, [-1.0])
