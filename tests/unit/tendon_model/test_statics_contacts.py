"""Contact forces of enveloping grasps: virtual work by finite differences, ejection, the state map."""

from __future__ import annotations

import numpy as np
import pytest

from tendon_model import compiled, kinematics
from tendon_model.design import GripperDesign
from tendon_model.statics import Contact, contact_forces, grasp_state_map
from tendon_model.statics._model import as_paired, springs

PAPER = GripperDesign.paper_optimum()


def _inner_normal(q, finger, link):
    a = kinematics.link_point(PAPER, q, finger, link, 0.0, "inner")
    b = kinematics.link_point(PAPER, q, finger, link, 0.0, "axis")
    return (a - b) / np.linalg.norm(a - b)


def test_contact_forces_satisfy_virtual_work_by_finite_differences():
    q = np.array([1.6, 1.1, 1.5, 1.3, 0.0])
    contacts = [Contact(1, "P", 0.05), Contact(1, "D", 0.03), Contact(2, "P", 0.04), Contact(2, "D", 0.05)]
    T = 60.0
    cf = contact_forces(PAPER, q, contacts, T)
    db, _ = as_paired(PAPER)
    tau = compiled.actuation_from_tensions(PAPER, q, T, T)[:4] + springs(db, q[None])[0]
    rng = np.random.default_rng(0)
    h = 1e-6
    for _ in range(5):
        dq = np.zeros(5)
        dq[:4] = rng.normal(size=4)
        # Work of joint torques + work of the contact forces (the object pushes along -n), both
        # from point displacements by central differences, must vanish at equilibrium.
        work = tau @ dq[:4]
        for c, f in zip(contacts, cf.forces, strict=True):
            p = lambda qq, c=c: kinematics.link_point(PAPER, qq, c.finger, c.link, c.s)  # noqa: E731
            dp = (p(q + h * dq) - p(q - h * dq)) / (2 * h)
            work += -f * _inner_normal(q, c.finger, c.link) @ dp
        assert abs(work) < 1e-6 * np.abs(tau).max()
    assert cf.residual < 1e-10


def test_dp_force_is_the_ip_torque_over_the_lever():
    # The DP normal force's lever about the IP is its distance s from the IP (face offset is along n).
    q = np.array([1.6, 1.1, 1.6, 1.1, 0.0])
    s_D = 0.03
    cf = contact_forces(PAPER, q, [Contact(1, "P", 0.05), Contact(1, "D", s_D)], 100.0)
    db, _ = as_paired(PAPER)
    Q_I = compiled.actuation_from_tensions(PAPER, q, 100.0, 100.0)[1] + springs(db, q[None])[0, 1]
    assert cf.forces[1] == pytest.approx(Q_I / s_D, rel=1e-9)


def test_weak_ip_arm_ejects_when_the_dp_is_tilted_far():
    # With R_I*sqrt(1+sin theta_I) - r_I small the IP spring wins once the DP tilts far:
    # the DP contact force would have to pull (ejection).
    d = GripperDesign.paper_optimum(R_I=0.008, r_I=0.007)
    q = np.array([1.2, d.theta_ofs - 1.2 + 1.2, 1.2, d.theta_ofs - 1.2 + 1.2, 0.0])
    cf = contact_forces(d, q, [Contact(1, "P", 0.05), Contact(1, "D", 0.02)], 20.0)
    assert bool(cf.ejects) and not bool(cf.stable)


def test_stopper_reaction_is_an_unknown_when_on_the_stopper():
    th = 1.6
    q = np.array([th, PAPER.theta_ofs - th, th, PAPER.theta_ofs - th, 0.0])
    cf = contact_forces(PAPER, q, [Contact(1, "D", 0.04)], 100.0)
    assert cf.residual < 1e-10
    assert cf.lambda_stopper[0] > 0 and cf.forces[0] > 0
    with pytest.raises(ValueError, match="2 unknowns"):
        contact_forces(PAPER, q, [Contact(1, "D", 0.04), Contact(1, "D", 0.02), Contact(1, "P", 0.02)], 1.0)


def test_state_map_matches_contact_forces_pointwise():
    m = grasp_state_map(PAPER, T_m=100.0)
    i, j, k, m_ = 2, 1, 0, 2
    th, ph = m.theta_M[i], m.phi[j]
    q = np.array([th, PAPER.theta_ofs - th + ph, th, PAPER.theta_ofs - th + ph, 0.0])
    cf = contact_forces(
        PAPER,
        q,
        [Contact(1, "P", m.s_P[k] * PAPER.l_P), Contact(1, "D", m.s_D[m_] * (PAPER.l_D - PAPER.tip_radius))],
        100.0,
    )
    assert m.force_P[i, j, k, m_] == pytest.approx(cf.forces[0], rel=1e-9)
    assert m.force_D[i, j, k, m_] == pytest.approx(cf.forces[1], rel=1e-9)
    assert 0.0 <= m.stable_fraction <= 1.0
    assert m.residual.max() < 1e-9


def test_ejection_free_fraction_is_the_maps_stable_fraction():
    """The metric's shortcut (no map assembled) gives the map's own numbers, bit for bit."""
    from tendon_model.design import DESIGN_SPACE, DesignBatch
    from tendon_model.statics.contacts import ejection_free_fraction

    X = DESIGN_SPACE.sample(64, seed=4)
    db = DesignBatch.from_vectors(X)
    expected = grasp_state_map(db).stable_fraction
    got = ejection_free_fraction(as_paired(db)[0], chunk=16)  # several blocks
    np.testing.assert_array_equal(got, expected)
    assert 0 < np.count_nonzero(expected < 1)  # a sample where some postures eject
