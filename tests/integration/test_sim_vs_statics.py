"""The simulator against the quasi-static model.

Reference numbers: the quasi-static unloaded-crawler switch tensions of the
SPEC (mode b at T_m = T_pt, mode c at T_m = T_pt + k_s*x_max, from eq. 2-6
with T_s = T_m), and the rigid-belt limit (blocked crawler: theta_c fixed).
"""

from __future__ import annotations

import pytest

from planar_sim.protocol import TrialProtocol
from planar_sim.trial import run_trial
from tendon_model.design import GripperDesign

PAPER = GripperDesign.paper_optimum()
CLOSE_ONLY = TrialProtocol(lift=False)


def _tension_at(t: float) -> float:
    return PAPER.T_max * t / CLOSE_ONLY.ramp_time


@pytest.mark.parametrize("obj", ["cyl:20", "box:150x30"])
def test_slider_switches_at_the_quasi_static_tensions(obj):
    """Mode b starts where the unloaded slider law says (T_pt, within 1.5 N: the belt is free until the
    object loads it); a load on the belt can only delay mode c past T_pt + k_s*x_max."""
    r = run_trial(PAPER, obj, CLOSE_ONLY, seed=0)
    assert r.valid
    T_b = _tension_at(r.mode_times["b"])
    assert T_b == pytest.approx(PAPER.T_pt, abs=1.5)
    if "c" in r.mode_times:
        assert _tension_at(r.mode_times["c"]) >= PAPER.T_pt + PAPER.k_s * PAPER.x_max - 1.5
        assert r.slider_travel == pytest.approx(PAPER.x_max, rel=1e-6)
    else:  # a loaded belt held the slider short of its end: T_s < T_m, x_s < x_max
        assert 0.0 < r.slider_travel < PAPER.x_max


def test_blocked_crawler_keeps_theta_c_and_free_crawler_travels():
    """Blocked: the belt does not move (theta_c = 0). Free: the belt travels at least the slider stroke
    (crawler travel equals slider travel plus what follows the joints)."""
    blocked = run_trial(PAPER, "box:150x30", CLOSE_ONLY.replace(crawler_blocked=True), seed=0)
    free = run_trial(PAPER, "box:150x30", CLOSE_ONLY, seed=0)
    assert blocked.valid and free.valid
    assert blocked.crawler_travel == 0.0
    assert free.crawler_travel >= PAPER.x_max
