"""The smooth CasADi parallel-grasp balance agrees with the NumPy statics it restates."""

from __future__ import annotations

import numpy as np
import pytest

from tendon_model.design import DESIGN_SPACE, DesignBatch, GripperDesign
from tendon_model.statics import METRIC_WIDTHS, casadi_statics, design_metrics, parallel_grasp

PAPER = GripperDesign.paper_optimum()

# Both sides evaluate the same closed form, f = (Q_M - Q_I) / (l_P sin(-alpha_P)) with the
# stopper reaction eliminated, in double precision but in a different order of operations
# (CasADi SX graph vs NumPy arrays). Their difference is rounding only: a few ulps, amplified
# by the cancellation in Q_M - Q_I and by 1/sin(alpha_P) near the toggle. Over 200 random designs
# of DESIGN_SPACE the worst relative difference seen was 6e-16; 1e-11 leaves four orders of margin.
RTOL = 1e-11


def _designs(n=8, seed=4):
    return np.vstack([PAPER.to_vector(), DESIGN_SPACE.sample(n, seed=seed, method="random")])


@pytest.mark.parametrize("constants", [{}, {"x_max": 0.015, "T_max": 80.0}])
def test_grasp_forces_match_parallel_grasp(constants):
    F = casadi_statics(constants)
    checked = 0
    for x in _designs():
        d = GripperDesign.from_vector(x, **constants)
        ref = parallel_grasp(d, np.array(METRIC_WIDTHS), d.T_max)
        ok = np.asarray(ref.feasible)  # the smooth form extrapolates past the joint ranges
        o = F(x=x)
        f = np.asarray(o["grasp_forces"]).ravel()
        np.testing.assert_allclose(f[ok], np.asarray(ref.force)[ok], rtol=RTOL)
        checked += ok.sum()
        assert float(o["T_switch_b"]) == pytest.approx(d.T_pt, rel=RTOL)
        assert float(o["T_switch_c"]) == pytest.approx(d.T_pt + d.k_s * d.x_max, rel=RTOL)
        assert float(o["switch_margin"]) == pytest.approx(d.T_max - d.T_pt - d.k_s * d.x_max, rel=RTOL)
    assert checked >= 20  # most widths of most designs are graspable


def test_other_widths_and_the_rest_aperture():
    widths = (0.030, 0.100)
    F = casadi_statics(widths=widths)
    X = _designs(4, seed=7)
    m = design_metrics(DesignBatch.from_vectors(X))
    for i, x in enumerate(X):
        d = GripperDesign.from_vector(x)
        ref = parallel_grasp(d, np.array(widths), d.T_max)
        ok = np.asarray(ref.feasible)
        o = F(x=x)
        np.testing.assert_allclose(
            np.asarray(o["grasp_forces"]).ravel()[ok], np.asarray(ref.force)[ok], rtol=RTOL
        )
        assert np.asarray(o["branch_c"]).shape == (2, 1)
        assert float(o["aperture_rest"]) == pytest.approx(m["aperture_rest"][i], rel=RTOL)


def test_function_is_cached_per_constants_and_widths():
    assert casadi_statics() is casadi_statics(widths=METRIC_WIDTHS)
    assert casadi_statics({"x_max": 0.015}) is not casadi_statics()
