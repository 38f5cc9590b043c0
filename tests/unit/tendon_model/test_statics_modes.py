"""Slider modes: switch tensions of the unloaded crawler, blocked belt going slack."""

from __future__ import annotations

import numpy as np
import pytest

from tendon_model.design import DESIGN_SPACE, DesignBatch, GripperDesign
from tendon_model.statics import free_switch_tensions, mode_curve
from tendon_model.statics._model import as_paired

PAPER = GripperDesign.paper_optimum()


def test_free_switches_at_T_pt_and_T_pt_plus_ks_xmax():
    # Paper Sec. III / SPEC: with an unloaded crawler the modes switch at T_pt and T_pt + k_s*x_max.
    b = DesignBatch.from_vectors(DESIGN_SPACE.sample(64, seed=1))
    db, _ = as_paired(b)
    Tb, Tc = free_switch_tensions(db)
    np.testing.assert_allclose(Tb, b.T_pt, rtol=1e-9)
    np.testing.assert_allclose(Tc, b.T_pt + b.k_s * b.x_max, rtol=1e-9)


def test_free_mode_curve_labels_follow_the_switches():
    T = np.array([0.0, 10.0, 23.9, 24.1, 50.0, 85.9, 86.1, 100.0])
    m = mode_curve(PAPER, T)
    assert m.mode.tolist() == ["a", "a", "a", "b", "b", "b", "c", "c"]
    assert float(m.T_switch_b) == pytest.approx(PAPER.T_pt)
    assert float(m.T_switch_c) == pytest.approx(PAPER.T_pt + PAPER.k_s * PAPER.x_max)
    np.testing.assert_allclose(m.T_s, T, atol=1e-8)
    # slider position: (T - T_pt)/k_s in mode b, clipped to [0, x_max]
    np.testing.assert_allclose(m.x_s, np.clip((T - PAPER.T_pt) / PAPER.k_s, 0, PAPER.x_max), atol=1e-9)
    assert m.converged.all()


def test_blocked_belt_goes_slack_when_finger2_flexes():
    # With theta_c held at 0, x_t = r_I*theta_I2 - r_M*theta_M2 + x_ofs falls below 0 as finger 2
    # flexes (on the parallel path x_t = -(r_I + r_M)*theta_M2), so T_s = 0 and the mode stays a.
    # (Just above finger 2's stopper release, about 4.8 N for the paper design, the IP flexes a
    # few micro-radians, pays out tendon and the stiff K keeps a small T_s: not slack yet.)
    m = mode_curve(PAPER, [0.0, 5.0, 20.0, 40.0], crawler="blocked")
    assert m.converged.all()
    assert (m.mode == "a").all()
    assert m.slack.tolist() == [False, False, True, True]
    assert 0 < m.T_s[1] < 1.0
    assert (m.x_t[2:] < 0).all()
    # Finger 2 gets no slider-side tension, so it differs from finger 1.
    assert not np.allclose(m.q[2, 0:2], m.q[2, 2:4])


def test_blocked_fingers_stop_at_the_centre_line():
    # Each DP's tip is kept on its side of the centre line when the fingers close unequally.
    m = mode_curve(PAPER, [60.0, 100.0], crawler="blocked")
    assert m.converged.all() and m.closing.in_range.all()
    f = m.closing.midline_force
    assert (f > 0).all()
    # Finger 1 sees T_m alone in both cases and presses like a free-crawler finger at zero width;
    # finger 2 has no slider-side tension and presses less.
    assert (f[:, 1] < f[:, 0]).all()


def test_blocked_belt_advanced_keeps_tension():
    # A belt pre-advanced by 10 mm stretches the slider run: T_s > 0 at low tension.
    m = mode_curve(PAPER, [2.0], crawler="blocked", theta_c=0.010)
    assert float(m.T_s[0]) > 0
    assert m.converged.all()


def test_unknown_crawler_mode_raises():
    with pytest.raises(ValueError, match="crawler"):
        mode_curve(PAPER, [1.0], crawler="stuck")
