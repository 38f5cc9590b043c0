"""The object's start placement (used by domain randomization)."""

from __future__ import annotations

import pytest

from analysis import Randomization, score_design
from planar_sim import TrialProtocol, run_trial
from tendon_model import GripperDesign, ProtocolError


def test_offset_moves_the_object_start():
    d = GripperDesign.paper_optimum()
    p = TrialProtocol(placement_offset=0.015, lift=False, ramp_time=0.05, hold_max=0.0)
    r = run_trial(d, "box:50x10", protocol=p, seed=0, trace=True)
    assert r.traces["obj_x"][0] == pytest.approx(0.015, abs=1e-9)
    r0 = run_trial(d, "box:50x10", protocol=p.replace(placement_offset=0.0), seed=0, trace=True)
    assert r0.traces["obj_x"][0] == pytest.approx(0.0, abs=1e-9)


def test_offset_bound_is_named():
    with pytest.raises(ProtocolError, match="placement_offset"):
        TrialProtocol(placement_offset=0.5)


def test_randomized_placement_is_drawn_per_trial_and_reproducible():
    d = GripperDesign.paper_optimum()
    rnd = Randomization(placement_offset=(-0.01, 0.01))
    a = score_design(d, objects=["box:50x30"], trials=2, seed=3, randomize=rnd)
    b = score_design(d, objects=["box:50x30"], trials=2, seed=3, randomize=rnd)
    assert a.to_dict()["objects"] == b.to_dict()["objects"]
    offsets = [r["placement_offset"] for r in a.objects[0].randomized]
    assert len(set(offsets)) == 2 and all(-0.01 <= x <= 0.01 for x in offsets)
    plain = score_design(d, objects=["box:50x30"], trials=2, seed=3)
    assert a.objects[0].lift_heights != plain.objects[0].lift_heights
