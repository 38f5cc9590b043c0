"""The precision-grasp band (tendon_model.statics.precision_band) against a hand calculation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tendon_model.compiled import actuation_from_tensions
from tendon_model.design import DESIGN_SPACE, DesignBatch, GripperDesign
from tendon_model.errors import ArgumentError
from tendon_model.statics import crawler_band, precision_band


def _hand_band(d: GripperDesign, w: float, mu_b: float = 1.0, mu_f: float = 0.5) -> dict:
    """The band of the paper's design pinching width ``w`` (m), worked out by hand (SI).

    1. Posture. Both DPs vertical (on their stoppers, theta_I = theta_ofs - theta_M), the inner
       faces at w/2 from the centre line: w/2 = l_M/2 + l_P cos(alpha_P) - t/2 with the PP
       angle alpha_P < 0 on the closing branch, theta_M = theta_ofs - pi/2 - alpha_P.
    2. Tendon torques. Eq. 1 is linear in the tensions; finger 1 sees T_m only, so its MP and
       IP torques are a_M*T_m and a_I*T_m with (a_M, a_I) eq. 1 at 1 N (the compiled eq. 1,
       itself checked against the printed equation in test_symbolic). With the belt free,
       T_s = T_m and finger 2 is finger 1 mirrored.
    3. Springs (eq. 8 with the DP parallel, deviation 0): the IP spring gives
       -k_e*theta_e_ofs on both joints, the MP spring -k_e*(theta_M + theta_e_ofs) on the MP.
    4. Contact. A horizontal face force F at s from the IP loads the IP with F*s and the MP
       with F*(s + L), L = -l_P*sin(alpha_P) the height of the MP above the IP. The stopper
       reaction lambda acts on both joints: MP  a_M T + S_M + lambda - F (s + L) = 0,
       IP  a_I T + S_I + lambda - F s = 0. Subtracting:
           F(T) = ((a_M - a_I) T - k_e (theta_M + theta_e_ofs)) / L,
           lambda(T) = F(T) s - a_I T + k_e theta_e_ofs.
    5. Edges. Contact: F(T_c) = 0. Drawn in (slider leaves its rest at T_s = T_pt with the
       object on the belt, sliding on finger 1): T - T_pt = mu_f F(T). Belt slips on the
       object: T - T_pt = mu_b F(T_pt) (finger 2 at T_s = T_pt). Stopper: lambda(T) >= 0,
       affine in T. Motor: T <= T_max. Band = min(upper edges) - max(lower edges).
    """
    t, k_e, th_e = d.link_thickness, d.k_e, d.theta_e_ofs
    c = (w / 2 - d.l_M / 2 + t / 2) / d.l_P
    aP = -math.acos(c)
    thM = d.theta_ofs - math.pi / 2 - aP
    thI = d.theta_ofs - thM
    q = np.array([thM, thI, thM, thI, 0.0])
    tau = actuation_from_tensions(d, q, 1.0, 1.0)
    a_M, a_I = float(tau[0]), float(tau[1])
    L = -d.l_P * math.sin(aP)
    s = d.l_D / 2
    F = lambda T: ((a_M - a_I) * T - k_e * (thM + th_e)) / L  # noqa: E731
    T_c = k_e * (thM + th_e) / (a_M - a_I)
    slope = (a_M - a_I) / L
    T_draw = (d.T_pt - mu_f * k_e * (thM + th_e) / L) / (1 - mu_f * slope)
    T_slip = d.T_pt + mu_b * F(d.T_pt)
    lam_a = slope * s - a_I  # lambda(T) = lam_a*T + lam_b
    lam_b = -k_e * (thM + th_e) * s / L + k_e * th_e
    lows, highs = [T_c], [d.T_max, T_draw, T_slip]
    (lows if lam_a > 0 else highs).append(-lam_b / lam_a)
    return {"T_low": max(lows), "T_high": min(highs), "T_c": T_c, "T_draw": T_draw, "F": F}


@pytest.mark.parametrize("width", [0.020, 0.050])
def test_band_of_the_paper_design_equals_the_hand_calculation(width):
    d = GripperDesign.paper_optimum()
    hand = _hand_band(d, width)
    b = precision_band(d, width)
    assert bool(b.feasible)
    # the same affine roots by two routes (hand formulas vs the statics' solved coefficients):
    # only round-off between them
    assert float(b.T_low) == pytest.approx(hand["T_low"], rel=1e-9)
    assert float(b.T_high) == pytest.approx(hand["T_high"], rel=1e-9)
    assert float(b.band) == pytest.approx(hand["T_high"] - hand["T_low"], rel=1e-9)
    assert float(b.force_high) == pytest.approx(hand["F"](hand["T_high"]), rel=1e-9)
    # for the paper's design the band runs from first contact to the draw-in (T_pt = 24 N plus
    # the finger friction on the object): some 24 N wide
    assert str(b.low_limit) == "contact" and str(b.high_limit) == "drawn_in"
    assert hand["T_c"] < d.T_pt < hand["T_high"] < d.T_max


def test_band_ends_where_the_crawler_band_starts():
    """Mode (a) ends where the crawler starts drawing the pinched object in (crawler_band, other code)."""
    d = GripperDesign.paper_optimum()
    for w in (0.020, 0.050, 0.080):
        cb = crawler_band(d, [w])
        assert float(precision_band(d, w).T_high) == pytest.approx(float(cb.T_low[0]), rel=1e-9)


def test_no_band_when_the_slider_moves_before_contact():
    """With T_pt below the contact tension the slider has left its rest when the fingers touch."""
    d = GripperDesign.paper_optimum(T_pt=3.0)
    b = precision_band(d, 0.050)
    assert not bool(b.feasible) and float(b.band) == 0.0 and str(b.low_limit) == "none"
    assert float(b.contact_tension) > 3.0


def test_band_grows_with_the_pretension_and_is_vectorized():
    base = GripperDesign.paper_optimum()
    bands = [float(precision_band(base.replace(T_pt=T), 0.020).band) for T in (10.0, 20.0, 30.0)]
    assert bands[0] < bands[1] < bands[2]
    X = DESIGN_SPACE.sample(16, seed=3)
    batch = precision_band(DesignBatch.from_vectors(X), 0.020)
    one = [float(precision_band(GripperDesign.from_vector(x), 0.020).band) for x in X]
    np.testing.assert_allclose(batch.band, one, rtol=1e-12, atol=1e-12)
    assert np.all(batch.band >= 0)


def test_too_wide_an_object_has_no_band():
    b = precision_band(GripperDesign.paper_optimum(), 0.250)
    assert not bool(b.feasible) and float(b.band) == 0.0


@pytest.mark.parametrize(
    "kw, field", [({"width": 0.0}, "width"), ({"mu_f": -1.0}, "mu_f"), ({"min_force": math.nan}, "min_force")]
)
def test_bad_arguments_name_the_field(kw, field):
    with pytest.raises(ArgumentError, match=field):
        precision_band(GripperDesign.paper_optimum(), **kw)
