"""Joint ranges in the statics: MP in [0, theta_M_max], IP up to theta_I_max (the simulator's limits).

Reference numbers are hand formulas of the planar geometry (written out here with ``math``), or
the same statics run with the ranges opened as far as a design allows (``theta_M_max = theta_ofs +
pi/2``, ``theta_I_max`` just below pi), where a range stop cannot bind on the compared states.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tendon_model import compiled, kinematics
from tendon_model.design import DesignBatch, GripperDesign
from tendon_model.statics import (
    Contact,
    contact_forces,
    crawler_band,
    design_metrics,
    free_closing,
    grasp_state_map,
    parallel_grasp,
    parallel_path,
)
from tendon_model.statics._model import as_paired, springs
from tendon_model.statics.closing import parallel_posture, posture_in_range
from tendon_model.statics.grasp import theta_M_for_face

PAPER = GripperDesign.paper_optimum()
#: Table I's shortest PP: the parallel DPs would meet at 152.2 degrees, past theta_M_max = 150.
SHORT_PP = GripperDesign.paper_optimum(l_P=0.060)
#: The paper design with a narrow MP range: the stopper releases on the MP range stop (25.1 N).
NARROW_MP = GripperDesign.paper_optimum(theta_M_max=1.8)
#: Releases its stopper early and curls: reaches both range stops.
CURLING = GripperDesign.paper_optimum(R_I=0.012, r_I=0.004, R_M=0.010)


def _open(d: GripperDesign) -> GripperDesign:
    """The same design with the widest ranges its validation allows."""
    return d.replace(theta_M_max=d.theta_ofs + math.pi / 2, theta_I_max=math.pi - 1e-3)


def _theta_meet_by_hand(d: GripperDesign) -> float:
    # Parallel DPs meet when l_M + 2*l_P*cos(theta_ofs - pi/2 - theta_M) - t = 0, closing branch.
    return d.theta_ofs - math.pi / 2 + math.acos((d.link_thickness - d.l_M) / (2 * d.l_P))


def _aperture_by_hand(d: GripperDesign, theta_M: float) -> float:
    return d.l_M + 2 * d.l_P * math.cos(d.theta_ofs - math.pi / 2 - theta_M) - d.link_thickness


def _balance_residual(d: GripperDesign, r) -> float:
    """Largest joint-torque residual with every reaction, written out here (not the solver's), N m.

    The solver stops at a KKT residual of 1e-9 N m (``solvers.TOL_FORCE``); callers allow 1e-8
    for the rounding of this independent recomputation.
    """
    db, _ = as_paired(d)
    q, T = r.q, r.T_m
    tau = compiled.actuation_from_tensions(db, q[None], T[None], T[None])[0, :, :4] + springs(db, q[None])[0]
    s_end = d.l_D - d.tip_radius
    J1 = kinematics.contact_jacobian(d, q, 1, "D", s_end)
    J2 = kinematics.contact_jacobian(d, q, 2, "D", s_end)
    f, lm, ls = r.finger_contact_force, r.lambda_mp, r.lambda_stopper
    mx, ix = r.lambda_mp_max, r.lambda_ip_max
    res = tau.copy()
    res[:, 0] += lm[:, 0] + ls[:, 0] + f * J1[:, 0, 0] - mx[:, 0]
    res[:, 1] += ls[:, 0] + f * J1[:, 0, 1] - ix[:, 0]
    res[:, 2] += lm[:, 1] + ls[:, 1] - f * J2[:, 0, 0] - mx[:, 1]
    res[:, 3] += ls[:, 1] - f * J2[:, 0, 1] - ix[:, 1]
    for lam in (lm, ls, mx, ix):
        assert (lam >= -1e-12).all()
    return float(np.abs(res).max())


def test_new_fields_flow_through_batches_per_design():
    b = DesignBatch.from_designs([PAPER, NARROW_MP, PAPER.replace(theta_I_max=2.5)])
    np.testing.assert_array_equal(b.theta_M_max, [PAPER.theta_M_max, 1.8, PAPER.theta_M_max])
    np.testing.assert_array_equal(b.theta_I_max, [PAPER.theta_I_max, PAPER.theta_I_max, 2.5])
    db, _ = as_paired(b)
    assert db.column("theta_M_max", 3).shape == (3, 1, 1)
    sub = db.take(np.array([2, 1]))
    np.testing.assert_array_equal(sub.theta_M_max, [PAPER.theta_M_max, 1.8])
    np.testing.assert_array_equal(sub.theta_I_max, [2.5, PAPER.theta_I_max])
    assert b[1].theta_M_max == 1.8 and b[2].theta_I_max == 2.5


def test_in_joint_range_checks_each_limit():
    th = PAPER.theta_ofs
    m, i = PAPER.theta_M_max, PAPER.theta_I_max
    q = np.array(
        [
            [0.0, th, 0.0, th, 0.0],  # initial pose: on the MP stop and the stopper
            [m, th - m, m, th - m, 0.0],  # parallel, MP on its range stop
            [1.0, i, 1.0, i, 0.0],  # IP on its range stop
            [m + 1e-6, th - m, m, th - m, 0.0],  # MP 1 past its range
            [-1e-6, th, 0.0, th, 0.0],  # MP 1 past its hard stop
            [1.0, i, 1.0, i + 1e-6, 0.0],  # IP 2 past its range
            [1.0, th - 1.0 - 1e-6, 1.0, th - 1.0, 0.0],  # DP 1 past the stopper
        ]
    )
    assert kinematics.in_joint_range(PAPER, q).tolist() == [True, True, True, False, False, False, False]
    assert kinematics.in_joint_range(PAPER, q, stopper=False)[-1]
    # A batch broadcasts as an outer product like every kinematics function.
    b = DesignBatch.from_designs([PAPER, NARROW_MP])
    assert kinematics.in_joint_range(b, q[1]).tolist() == [True, False]


def test_dps_meeting_beyond_theta_M_max_end_closing_on_the_mp_limit():
    d = SHORT_PP
    # 30 deg + arccos((16 - 80) / 120) = 152.231 deg, past theta_M_max = 150 deg.
    assert _theta_meet_by_hand(d) == pytest.approx(math.radians(152.231), abs=1e-5)
    p = parallel_path(d)
    assert p.theta_meet[0] == pytest.approx(_theta_meet_by_hand(d), rel=1e-12)
    assert p.end_state[0] == "mp_limit"
    assert p.theta_end[0] == d.theta_M_max  # min(theta_meet, theta_M_max): exact
    assert p.theta_M[0, -1] == d.theta_M_max
    T_end = float(p.closing_end_tension[0])
    assert np.isfinite(T_end)
    T = np.array([0.9 * T_end, 1.01 * T_end, 50.0, 100.0])
    r = free_closing(d, T)
    assert r.converged.all() and r.in_range.all()
    assert r.phase.tolist() == ["parallel", "mp_limit", "mp_limit", "mp_limit"]
    assert r.q[0, 0] < d.theta_M_max
    # On the range stop: the active row theta_M_max - theta_M = 0 is met to rounding (the
    # solver's constraint tolerance is 1e-10 rad), both fingers alike, the DP still parallel.
    np.testing.assert_allclose(r.q[1:, [0, 2]], d.theta_M_max, atol=1e-12)
    np.testing.assert_allclose(r.q[1:, [1, 3]], d.theta_ofs - d.theta_M_max, atol=1e-12)
    assert (r.lambda_mp_max[1:] > 0).all() and (r.lambda_mp_max[0] == 0).all()
    assert (r.lambda_stopper[1:] > 0).all() and (r.finger_contact_force == 0).all()
    # The DPs stay apart by the parallel aperture at theta_M_max (hand formula: 4.0 mm).
    gap = _aperture_by_hand(d, d.theta_M_max)
    assert gap == pytest.approx(0.004, abs=1e-9)
    np.testing.assert_allclose(r.aperture[1:], gap, atol=1e-9)
    assert _balance_residual(d, r) < 1e-8
    # With the range opened the same design closes to 152.2 degrees and the DPs meet.
    wide = free_closing(_open(d), [100.0])
    assert wide.phase[0] == "fingers_met"
    assert wide.q[0, 0] == pytest.approx(_theta_meet_by_hand(d), abs=1e-9)


def test_paper_design_results_are_unchanged_inside_the_range():
    # The paper's DPs meet at 140.4 deg < 150 deg and its stopper never releases, so no range stop
    # binds. Reference: the same statics with the ranges opened (theta_M_max = theta_ofs + pi/2).
    # The two solves differ only by the KKT rows of the inactive range stops (lambda = 0), so the
    # equilibria agree to the solver's rounding, far inside its 1e-9 N m residual tolerance.
    ref_design = _open(PAPER)
    T = np.linspace(0.0, 100.0, 41)
    a, b = free_closing(PAPER, T), free_closing(ref_design, T)
    assert a.converged.all() and b.converged.all()
    assert a.phase.tolist() == b.phase.tolist()
    assert set(a.phase) == {"stops", "parallel", "fingers_met"}
    np.testing.assert_allclose(a.q, b.q, atol=1e-12)
    np.testing.assert_allclose(a.finger_contact_force, b.finger_contact_force, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(a.lambda_stopper, b.lambda_stopper, atol=1e-12)
    assert (a.lambda_mp_max == 0).all() and (a.lambda_ip_max == 0).all()
    # Closing ends where the DPs meet, 140.35 deg (hand formula), as before the ranges existed.
    assert a.q[-1, 0] == pytest.approx(_theta_meet_by_hand(PAPER), abs=1e-9)
    assert math.degrees(_theta_meet_by_hand(PAPER)) == pytest.approx(140.354, abs=1e-3)
    pa, pb = parallel_path(PAPER), parallel_path(ref_design)
    assert pa.end_state[0] == pb.end_state[0] == "fingers_met"
    for k in ("theta_end", "closing_onset_tension", "closing_end_tension", "ip_flexion_onset_tension"):
        np.testing.assert_array_equal(getattr(pa, k), getattr(pb, k), err_msg=k)
    widths = [0.008, 0.02, 0.05, 0.08, 0.15]
    np.testing.assert_array_equal(
        parallel_grasp(PAPER, widths, 100.0).force, parallel_grasp(ref_design, widths, 100.0).force
    )
    ma, mb = design_metrics(PAPER).row(0), design_metrics(ref_design).row(0)
    assert ma == mb
    # Not vacuous: where a range stop does bind, the two differ.
    assert parallel_path(SHORT_PP).end_state[0] != parallel_path(_open(SHORT_PP)).end_state[0]


def test_stopper_released_on_the_mp_range_stop_then_the_ip_stops_at_theta_I_max():
    d = NARROW_MP
    p = parallel_path(d)
    assert p.end_state[0] == "mp_limit"
    T_rel = float(p.ip_flexion_onset_tension[0])
    assert p.ip_flexion_onset_theta_M[0] == d.theta_M_max
    # On the range stop the IP balance alone sets the stopper reaction: lambda_s = -(T*a_I + S_I)
    # with the per-newton IP arm a_I and the IP spring torque S_I at the parallel posture there.
    db, _ = as_paired(d)
    q = parallel_posture(db, np.array([[d.theta_M_max]]))
    a_I = compiled.actuation_from_tensions(db, q, 1.0, 1.0)[0, 0, 1]
    S_I = springs(db, q)[0, 0, 1]
    assert T_rel == pytest.approx(-S_I / a_I, rel=1e-12)
    assert T_rel == pytest.approx(25.09, abs=0.01)  # the value docs/statics.md quotes
    r = free_closing(d, [0.99 * T_rel, 1.01 * T_rel, 100.0, 300.0])
    assert r.converged.all()
    assert r.phase.tolist() == ["mp_limit", "mp_limit", "mp_limit", "ip_limit"]
    np.testing.assert_allclose(r.q[:, 0], d.theta_M_max, atol=1e-12)
    phi = r.q[:, 0] + r.q[:, 1] - d.theta_ofs
    assert abs(phi[0]) < 1e-12 and r.lambda_stopper[0, 0] > 0
    assert (phi[1:] > 1e-3).all() and (r.lambda_stopper[1:] == 0).all()
    # At 300 N the IP rests on its range stop, as far as it may go.
    assert r.q[3, 1] == pytest.approx(d.theta_I_max, abs=1e-12)
    assert r.lambda_ip_max[3, 0] > 0
    assert (r.q[:, [1, 3]] <= d.theta_I_max + 1e-12).all()
    assert _balance_residual(d, r) < 1e-8


def test_curling_design_stops_at_both_range_stops():
    T = np.array([40.0, 50.0, 100.0])
    r = free_closing(CURLING, T)
    assert r.converged.all()
    assert r.phase.tolist() == ["mp_limit", "ip_limit", "ip_limit"]
    assert (r.q[:, [0, 2]] <= CURLING.theta_M_max + 1e-12).all()
    np.testing.assert_allclose(r.q[1:, [1, 3]], CURLING.theta_I_max, atol=1e-12)
    assert _balance_residual(CURLING, r) < 1e-8
    # Without the ranges the MP flexes on to 197 degrees at 50 N (the PP folds into the palm).
    wide = free_closing(_open(CURLING), [50.0])
    assert wide.q[0, 0] > math.radians(190)
    # The folded posture is outside the planar model's range either way (DP tilted > 90 deg).
    assert not r.in_range[1:].any()


def test_width_that_needs_theta_M_beyond_the_range_is_infeasible():
    d = SHORT_PP
    narrowest = _aperture_by_hand(d, d.theta_M_max)  # 4.0 mm: the faces at theta_M_max
    db, _ = as_paired(d)
    th, ok = theta_M_for_face(db, np.array([[0.5 * (narrowest - 1e-3), 0.5 * (narrowest + 1e-3)]]))
    assert ok.tolist() == [[False, True]]
    assert th[0, 0] > d.theta_M_max  # the angle it would need is reported, not clipped
    r = parallel_grasp(d, [narrowest - 1e-3, narrowest + 1e-3], 100.0)
    assert r.feasible.tolist() == [False, True]
    assert r.force[0] == 0.0 and r.force[1] > 0
    assert r.theta_M1[0] > d.theta_M_max >= r.theta_M1[1]
    # The same width is graspable with the range opened (only the range makes it infeasible).
    assert bool(parallel_grasp(_open(d), narrowest - 1e-3, 100.0).feasible)
    # posture_in_range agrees on the parallel postures.
    q = parallel_posture(db, th)
    assert posture_in_range(db, q).tolist() == [[False, True]]


def test_blocked_balanced_pair_stays_inside_the_mp_range():
    # Paper design, belt blocked, 80 mm: the balanced pair would need finger 1's MP at 150.5 deg
    # (object shifted 54.6 mm towards finger 2; measured with the range opened), past 150 deg.
    wide = parallel_grasp(_open(PAPER), 0.08, 100.0, crawler="blocked")
    assert bool(wide.balanced) and float(wide.theta_M1) > PAPER.theta_M_max
    r = parallel_grasp(PAPER, [0.08, 0.12], 100.0, crawler="blocked")
    assert r.balanced.tolist() == [False, True]
    assert np.isnan(r.force[0])
    assert r.theta_M1[1] <= PAPER.theta_M_max
    # A 120 mm object balances well inside the range: the same pair as with the range opened.
    ref = parallel_grasp(_open(PAPER), 0.12, 100.0, crawler="blocked")
    assert r.force[1] == pytest.approx(float(ref.force), rel=1e-9)


def test_crawler_band_leaves_out_widths_beyond_the_range():
    d = PAPER.replace(theta_M_max=math.radians(120.0))
    # Hand formula: at 120 deg the parallel aperture is 80 + 2*92*cos(-90 deg) - 16 = 64 mm.
    assert _aperture_by_hand(d, d.theta_M_max) == pytest.approx(0.064, abs=1e-12)
    band = crawler_band(d, widths=[0.05, 0.08, 0.15])
    assert np.isinf(band.T_low[0]) and np.isinf(band.contact_tension[0])
    assert np.isfinite(band.T_low[1:]).all()
    only = crawler_band(d, widths=[0.08, 0.15])
    assert float(band.band_low) == float(only.band_low)
    assert float(band.travel_min) == float(only.travel_min)


def test_contact_forces_flag_postures_out_of_range_and_use_range_stop_reactions():
    d = PAPER
    th = d.theta_M_max
    # DP tilted 20 deg past parallel with the MP on its range stop, one DP contact: the second
    # unknown is the range stop's reaction, like the MP hard stop's at theta_M = 0.
    q = np.array([th, d.theta_ofs - th + 0.35, th, d.theta_ofs - th + 0.35, 0.0])
    s_D = 0.03
    cf = contact_forces(d, q, [Contact(1, "D", s_D)], 100.0)
    assert bool(cf.in_range) and cf.residual < 1e-10
    # IP balance by hand: the DP force's lever about the IP is s, so f = Q_I / s.
    db, _ = as_paired(d)
    tau = compiled.actuation_from_tensions(d, q, 100.0, 100.0)[:4] + springs(db, q[None])[0]
    assert cf.forces[0] == pytest.approx(tau[1] / s_D, rel=1e-9)
    # MP balance: tau_M + J^T(-f n) - lambda_max = 0.
    J = kinematics.contact_jacobian(d, q, 1, "D", s_D)
    a = kinematics.link_point(d, q, 1, "D", 0.0, "inner") - kinematics.link_point(d, q, 1, "D", 0.0, "axis")
    n = a / np.linalg.norm(a)
    lam = tau[0] - cf.forces[0] * (J.T @ n)[0]
    assert float(cf.lambda_mp_max[0]) == pytest.approx(lam, rel=1e-9)
    # An enveloping grasp that holds (both forces > 0) at theta_M = 100 deg; with a design whose MP
    # range ends at 90 deg the forces are the same, but the posture is flagged and not stable.
    q2 = np.array([math.radians(100.0), d.theta_ofs - math.radians(100.0) + 0.5, 0.0, d.theta_ofs, 0.0])
    pair = [Contact(1, "P", 0.05), Contact(1, "D", s_D)]
    ok = contact_forces(d, q2, pair, 100.0)
    assert bool(ok.in_range) and bool(ok.stable) and (ok.forces > 0).all()
    short = contact_forces(d.replace(theta_M_max=math.radians(90.0)), q2, pair, 100.0)
    np.testing.assert_array_equal(short.forces, ok.forces)
    assert not bool(short.in_range) and not bool(short.stable)


def test_grasp_state_map_marks_postures_beyond_the_range():
    d = PAPER.replace(theta_M_max=math.radians(110.0))
    grid = np.radians([60.0, 80.0, 100.0, 120.0])
    m = grasp_state_map(d, T_m=100.0, theta_M=grid)
    assert m.in_range[:3].all() and not m.in_range[3].any()
    assert (m.state[3] == 4).all() and (m.state[:3] != 4).all()
    # The stable fraction is over the in-range postures: the map of those alone.
    inside = grasp_state_map(d, T_m=100.0, theta_M=grid[:3])
    assert float(m.stable_fraction) == pytest.approx(float(inside.stable_fraction), rel=1e-12)
    np.testing.assert_array_equal(m.state[:3], inside.state)


def test_vectorized_batch_agrees_with_each_design():
    designs = [PAPER, SHORT_PP, NARROW_MP, PAPER.replace(theta_M_max=math.radians(120.0)), CURLING]
    b = DesignBatch.from_designs(designs)
    p = parallel_path(b)
    assert p.end_state.tolist() == ["fingers_met", "mp_limit", "mp_limit", "mp_limit", "ip_flexion"]
    widths = [0.008, 0.02, 0.05, 0.08, 0.15]
    pg = parallel_grasp(b, widths, 100.0)
    mb = design_metrics(b, chunk=2)
    T = np.array([2.0, 8.0, 40.0, 100.0])
    fb = free_closing(b, T)
    for i, d in enumerate(designs):
        pi_ = parallel_path(d)
        for k in ("theta_end", "end_state", "closing_end_tension", "ip_flexion_onset_tension"):
            assert getattr(p, k)[i] == getattr(pi_, k)[0], (i, k)
        g = parallel_grasp(d, widths, 100.0)
        np.testing.assert_array_equal(pg.feasible[i], g.feasible)
        np.testing.assert_array_equal(pg.force[i], g.force)
        # Same arithmetic in blocks of 2 and of 1 (rounding only, as in test_statics_metrics).
        row = design_metrics(d).row(0)
        for k, v in row.items():
            assert mb[k][i] == pytest.approx(v, rel=1e-9, abs=1e-12), (i, k)
        # The batched Newton takes the same steps per problem; 1e-9 rad is the solver's gap
        # tolerance (solvers.TOL_G), far above the rounding that separates the two.
        fi = free_closing(d, T)
        assert fb.phase[i].tolist() == fi.phase.tolist()
        np.testing.assert_allclose(fb.q[i], fi.q, atol=1e-9)
    # The narrow-range design loses the widths its MP range cannot close to (64 mm at 120 deg).
    assert pg.feasible[3].tolist() == [False, False, False, True, True]
    assert mb["grasp_force_min"][3] == 0.0
