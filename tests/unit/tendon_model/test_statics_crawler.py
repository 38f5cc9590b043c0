"""Draw-in band: the defining force balances hold at its edges; limits behave."""

from __future__ import annotations

import numpy as np
import pytest

from tendon_model.design import GripperDesign
from tendon_model.statics import crawler_band
from tendon_model.statics._model import as_paired
from tendon_model.statics.closing import parallel_posture
from tendon_model.statics.grasp import finger_parallel_force, theta_M_for_face

PAPER = GripperDesign.paper_optimum()


def _centred_forces(d, w, T_m, T_s):
    db, _ = as_paired(d)
    th, _ = theta_M_for_face(db, np.array([[w / 2]]))
    q = parallel_posture(db, th)
    f1 = finger_parallel_force(db, q, 1, T_m, T_s, 0.0)["force"][0, 0]
    f2 = finger_parallel_force(db, q, 2, T_m, T_s, 0.0)["force"][0, 0]
    return f1, f2


def test_band_edges_satisfy_the_belt_balance():
    mu_f = 0.5
    b = crawler_band(PAPER, mu_f=mu_f)
    assert b.converged
    for k, w in enumerate(b.widths):
        T_lo = b.T_low[k]
        assert np.isfinite(T_lo)
        f1, _ = _centred_forces(PAPER, w, T_lo, PAPER.T_pt)
        # belt force at the start of draw-in = friction on finger 1 (recomputed from the finger model)
        assert T_lo - PAPER.T_pt == pytest.approx(mu_f * f1, rel=1e-9)
        T_s_end = PAPER.T_pt + PAPER.k_s * PAPER.x_max
        f1h, _ = _centred_forces(PAPER, w, b.T_high[k], T_s_end)
        assert b.T_high[k] - T_s_end == pytest.approx(mu_f * f1h, rel=1e-9)
    assert 0 < b.band_width <= PAPER.T_max
    assert 0 < b.travel_min <= PAPER.x_max


def test_frictionless_finger_draws_in_from_T_pt():
    b = crawler_band(PAPER, mu_f=0.0)
    # Nothing resists: drawing in starts where the slider yields (T_pt), unless contact comes later.
    np.testing.assert_allclose(b.T_low, np.maximum(PAPER.T_pt, b.contact_tension), rtol=1e-12)
    np.testing.assert_allclose(b.travel, PAPER.x_max)  # T_pt + k_s*x_max = 86 N < T_max


def test_more_friction_or_weight_narrows_the_band():
    base = crawler_band(PAPER)
    grippy = crawler_band(PAPER, mu_f=0.8)
    heavy = crawler_band(PAPER, weight=5.0)
    assert (grippy.T_low > base.T_low).all() and (heavy.T_low > base.T_low).all()
    assert grippy.band_width < base.band_width


def test_belt_that_cannot_transmit_gives_no_band():
    b = crawler_band(PAPER, mu_b=0.1, mu_f=0.5)
    assert not b.transmittable.any()
    assert b.band_width == 0.0


def test_bad_friction_raises():
    with pytest.raises(ValueError, match="mu_b"):
        crawler_band(PAPER, mu_b=-1.0)
