"""Parallel grasp: force by virtual work, stopper condition, symmetry, balanced pair."""

from __future__ import annotations

import numpy as np
import pytest

from tendon_model import compiled, kinematics
from tendon_model.design import DESIGN_SPACE, DesignBatch, GripperDesign
from tendon_model.statics import parallel_grasp
from tendon_model.statics._model import as_paired, springs
from tendon_model.statics.grasp import finger_parallel_force, theta_M_for_face

PAPER = GripperDesign.paper_optimum()
WIDTHS = np.array([0.010, 0.020, 0.050, 0.080, 0.100, 0.150])


def _virtual_work_force(d: GripperDesign, width: float, T: float, h: float = 1e-6) -> float:
    """f from virtual work along the parallel path, with the face motion by finite differences.

    Moving theta_M by dtheta (theta_I = theta_ofs - theta_M) does work (Q_M - Q_I)*dtheta on the
    joints and moves the face outwards by dD; equilibrium: (Q_M - Q_I) dtheta + f dD = 0.
    """
    db, _ = as_paired(d)
    th = float(theta_M_for_face(db, np.array([[width / 2]]))[0][0, 0])
    q = np.array([th, d.theta_ofs - th, th, d.theta_ofs - th, 0.0])
    tau = compiled.actuation_from_tensions(d, q, T, T)[:4] + springs(db, q[None])[0]
    D = lambda t: float(kinematics.aperture_parallel(d, t)) / 2  # noqa: E731
    dD = (D(th + h) - D(th - h)) / (2 * h)
    return -(tau[0] - tau[1]) / dD


def test_theta_for_face_inverts_the_kinematics():
    db, _ = as_paired(PAPER)
    th, ok = theta_M_for_face(db, (WIDTHS / 2)[None])
    assert ok.all()
    np.testing.assert_allclose(kinematics.aperture_parallel(PAPER, th[0]), WIDTHS, atol=1e-12)
    # closing branch: the PP points below horizontal
    assert (th > PAPER.theta_ofs - np.pi / 2).all()


def test_force_equals_virtual_work_and_is_independent_of_contact_height():
    r = parallel_grasp(PAPER, WIDTHS, 100.0)
    ref = [_virtual_work_force(PAPER, w, 100.0) for w in WIDTHS]
    np.testing.assert_allclose(r.force, ref, rtol=1e-7)
    for s in (0.0, 0.02, PAPER.l_D - PAPER.tip_radius):
        np.testing.assert_allclose(parallel_grasp(PAPER, WIDTHS, 100.0, s=s).force, r.force, rtol=1e-12)


def test_paper_design_force_is_flat_and_about_50_N():
    # Coordinator's hand estimate for the paper design at 100 N: ~48-52 N over 10-150 mm
    # (the prototype measured "flat, above 20 N", with transmission friction the model lacks).
    r = parallel_grasp(PAPER, WIDTHS, 100.0)
    assert r.feasible.all()
    assert (r.force > 45).all() and (r.force < 54).all()
    assert r.force.min() / r.force.max() > 0.85


def test_stopper_holds_iff_contact_below_s_min():
    r = parallel_grasp(PAPER, 0.05, 100.0)
    s_min = float(r.s_min1)
    assert 0 < s_min < PAPER.l_D
    lo = parallel_grasp(PAPER, 0.05, 100.0, s=max(s_min - 1e-3, 0.0))
    hi = parallel_grasp(PAPER, 0.05, 100.0, s=s_min + 1e-3)
    assert not bool(lo.stopper_holds) and bool(hi.stopper_holds)
    # IP balance by hand: lambda_s = f*s - Q_I (the DP normal force's lever about the IP is s).
    db, _ = as_paired(PAPER)
    th = float(r.theta_M1)
    q = np.array([[th, PAPER.theta_ofs - th, th, PAPER.theta_ofs - th, 0.0]])
    Q_I = compiled.actuation_from_tensions(PAPER, q[0], 100.0, 100.0)[1] + springs(db, q[None])[0, 0, 1]
    assert float(hi.lambda_s1) == pytest.approx(float(hi.force) * (s_min + 1e-3) - Q_I, rel=1e-9)


def test_free_crawler_is_symmetric_and_blocked_balances():
    free = parallel_grasp(PAPER, WIDTHS, 100.0)
    np.testing.assert_allclose(free.force_finger1, free.force_finger2, rtol=1e-12)
    assert np.all(free.offset == 0)
    blk = parallel_grasp(PAPER, WIDTHS, 100.0, crawler="blocked")
    ok = blk.converged & blk.feasible
    assert ok.any()
    db, _ = as_paired(PAPER)
    # At the balanced posture both fingers' forces agree (recomputed finger by finger).
    q = np.stack(
        [
            blk.theta_M1,
            PAPER.theta_ofs - blk.theta_M1,
            blk.theta_M2,
            PAPER.theta_ofs - blk.theta_M2,
            np.zeros_like(blk.theta_M1),
        ],
        -1,
    )[None]
    f1 = finger_parallel_force(db, q, 1, 100.0, blk.T_s[None], 0.0)["force"][0]
    f2 = finger_parallel_force(db, q, 2, 100.0, blk.T_s[None], 0.0)["force"][0]
    np.testing.assert_allclose(f1[ok], f2[ok], rtol=1e-6)
    # The slider-side tension never exceeds the motor side's in the blocked pinch (finger 2 weaker).
    assert (blk.force_finger2 <= blk.force_finger1 + 1e-9).all()


def test_width_beyond_rest_aperture_is_infeasible():
    rest = float(kinematics.aperture_parallel(PAPER, 0.0))
    r = parallel_grasp(PAPER, [0.05, rest + 0.001], 100.0)
    assert r.feasible.tolist() == [True, False]
    assert r.force[1] == 0.0


def test_batch_rows_equal_single_designs():
    X = DESIGN_SPACE.sample(4, seed=3)
    b = DesignBatch.from_vectors(X)
    rb = parallel_grasp(b, WIDTHS, 80.0)
    for i in range(4):
        np.testing.assert_allclose(rb.force[i], parallel_grasp(b[i], WIDTHS, 80.0).force, rtol=1e-12)


def test_bad_input_raises():
    with pytest.raises(ValueError, match="width"):
        parallel_grasp(PAPER, -0.01, 100.0)
    with pytest.raises(ValueError, match="crawler"):
        parallel_grasp(PAPER, 0.05, 100.0, crawler="jammed")
    with pytest.raises(ValueError, match="s must"):
        parallel_grasp(PAPER, 0.05, 100.0, s=1.0)
