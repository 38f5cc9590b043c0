"""Designs from across the design space run without invalid trials (the joints hold under 100 N).

The three vectors are designs an Optuna study over ``DESIGN_SPACE`` sampled that used to end
invalid on the 50x10 box in every seed: the IP1 pivot stretched 6.4 mm, the stopper overshot
0.21 rad, the fingers wound round the palm (theta_M = 7.7 rad) and flung the box off the ground's
end. Causes: Pymunk's default joint correction (0.63% of the error per 1 ms step) and no MP flexion
range stop (see docs/simulation.md). Short protocol (0.2 m lift cap): the failures were in the closing.
"""

from __future__ import annotations

import warnings

import pytest

from planar_sim.protocol import TrialProtocol
from planar_sim.trial import run_trial
from tendon_model.design import DESIGN_SPACE, GripperDesign

SHORT = TrialProtocol(lift_cap=0.2)

STUDY_DESIGNS = {
    "wound round the palm": (0.075775, 0.06143, 0.07918, 0.006466, 0.008446, 0.019525, 3093.81, 29.2998),
    "IP1 torn in closing": (0.065647, 0.060155, 0.078656, 0.006836, 0.008268, 0.016719, 2122.92, 25.2178),
    "stopper overshot": (0.072909, 0.062749, 0.079071, 0.00677, 0.008874, 0.017834, 2137.37, 21.8187),
}


@pytest.mark.parametrize("name", sorted(STUDY_DESIGNS))
def test_formerly_invalid_study_designs_are_valid(name):
    r = run_trial(GripperDesign.from_vector(STUDY_DESIGNS[name]), "box:50x10", SHORT, seed=0, trace=True)
    assert r.valid, r.invalid_reason
    # The MP range stop holds within the validity check's stop tolerance.
    d = GripperDesign.from_vector(STUDY_DESIGNS[name])
    assert r.joint_extremes["theta_M1"][1] <= d.theta_M_max + SHORT.max_stop_violation
    assert r.joint_extremes["theta_M2"][1] <= d.theta_M_max + SHORT.max_stop_violation


@pytest.mark.slow
def test_sampled_designs_have_no_invalid_trials():
    """Four designs of a Sobol sample on two objects that load the joints most (thin wide box, small
    cylinder), one seed each."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Sobol balance warning for n not a power of 2
        X = DESIGN_SPACE.sample(4, seed=7)
    bad = []
    for x in X:
        for obj in ("box:150x10", "cyl:20"):
            r = run_trial(GripperDesign.from_vector(x), obj, SHORT, seed=0)
            if not r.valid:
                bad.append((tuple(x), obj, r.invalid_reason))
    assert not bad
