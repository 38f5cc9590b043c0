"""Scores: eq. 11 and its alternatives, seeds, invalid trials, randomization, workers."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from analysis_fakes import FakeTrial, density_trial, toy_trial

from analysis.scoring import (
    DesignScore,
    ObjectScore,
    Randomization,
    ScoreFunction,
    combine_scores,
    score_design,
    trial_seeds,
)
from tendon_model.design import GripperDesign
from tendon_model.errors import ProtocolError, UnknownKeyError

OBJS = ["box:50x10", "cyl:20", "cyl:8"]


def test_combine_scores_matches_eq11_by_hand():
    # eq. 11 with m-trial means 0.1, 0.5, 0 m: (1.1)(1.5)(1.0) = 1.65
    c = combine_scores([0.1, 0.5, 0.0])
    assert c["score"] == pytest.approx(1.65)
    assert c["mean"] == pytest.approx(0.2)
    assert c["minimum"] == 0.0


def test_trial_seeds_are_distinct_and_reproducible():
    seeds = {trial_seeds(0, i, j)[0] for i in range(7) for j in range(4)}
    assert len(seeds) == 28
    assert trial_seeds(3, 1, 2)[0] != trial_seeds(4, 1, 2)[0]


def test_trial_seeds_are_the_same_in_another_process():
    """Seeds depend on (seed, object, trial) only: not on hash randomization, the clock or call order."""
    import subprocess
    import sys

    here = [trial_seeds(3, 1, 2)[0], trial_seeds(3, 1, 2)[1].generate_state(2).tolist()]
    code = (
        "from analysis.scoring import trial_seeds; trial_seeds(0, 0, 0); "
        "s = trial_seeds(3, 1, 2); print(s[0], *s[1].generate_state(2).tolist())"
    )
    for hashseed in ("1", "2"):
        out = subprocess.run(
            [sys.executable, "-c", code],
            capture_output=True,
            text=True,
            check=True,
            env={**__import__("os").environ, "PYTHONHASHSEED": hashseed},
        ).stdout.split()
        assert [int(out[0]), [int(v) for v in out[1:]]] == here


def test_score_is_mean_heights_product():
    d = GripperDesign.paper_optimum()
    s = score_design(d, OBJS, trials=3, seed=5, trial_fn=toy_trial)
    assert s.valid and s.n_invalid == 0
    means = [np.mean(o.lift_heights) for o in s.objects]
    assert s.score == pytest.approx(np.prod(1 + np.array(means)))
    assert s.minimum == pytest.approx(min(means))
    for o in s.objects:  # each trial's height is the toy's function of its own seed
        for h, sd in zip(o.lift_heights, o.seeds, strict=True):
            assert h == toy_trial(d, o.object, seed=sd).lift_height


def test_score_invariant_to_worker_count():
    d = GripperDesign.paper_optimum()
    s1 = score_design(d, OBJS, trials=4, seed=2, trial_fn=toy_trial, workers=1)
    s2 = score_design(d, OBJS, trials=4, seed=2, trial_fn=toy_trial, workers=2)
    assert s1.to_dataframe().equals(s2.to_dataframe())
    assert s1.score == s2.score


def test_invalid_trials_flag_the_design_and_are_not_scored():
    d = GripperDesign.paper_optimum(T_pt=45.0)  # the toy's cyl:8 trials are invalid above 40 N
    s = score_design(d, OBJS, trials=2, trial_fn=toy_trial)
    assert not s.valid and s.n_invalid == 2
    assert math.isnan(s.score) and math.isnan(s.mean) and math.isnan(s.minimum)
    vt = s.score_valid_trials
    means = [np.mean(s.objects[0].lift_heights), np.mean(s.objects[1].lift_heights), 0.0]
    assert vt["score"] == pytest.approx(np.prod(1 + np.array(means)))
    js = json.loads(s.to_json())
    assert js["score"] is None and js["valid"] is False
    assert js["objects"][2]["outcomes"] == ["invalid", "invalid"]


def test_json_shape():
    s = score_design(GripperDesign.paper_optimum(), OBJS, trials=2, seed=1, trial_fn=toy_trial)
    js = json.loads(s.to_json())
    assert set(js) >= {"score", "objects", "seed", "versions", "design", "protocol"}
    assert [o["object"] for o in js["objects"]] == OBJS
    assert all(len(o["outcomes"]) == 2 and o["mean_lift_height"] > 0 for o in js["objects"])


def test_randomization_is_drawn_per_trial_and_applied():
    from planar_sim.protocol import TrialProtocol

    r = Randomization(friction_scale=(0.5, 1.5), mass_scale=(0.8, 1.2), placement_offset=(-0.005, 0.005))
    d = GripperDesign.paper_optimum()
    p = TrialProtocol()
    s = score_design(d, OBJS[:2], trials=3, seed=0, protocol=p, randomize=r, trial_fn=toy_trial)
    drawn = [x for o in s.objects for x in o.randomized]
    f = [x["friction_scale"] for x in drawn]
    assert len(set(f)) == 6 and all(0.5 <= v <= 1.5 for v in f)
    assert all(-0.005 <= x["placement_offset"] <= 0.005 for x in drawn)
    # the toy's height scales with mu_belt: the friction draw must have reached the protocol
    o = s.objects[0]
    for h, sd, x in zip(o.lift_heights, o.seeds, o.randomized, strict=True):
        expected = toy_trial(d, o.object, p.replace(friction_belt=x["friction_scale"]), sd).lift_height
        assert h == pytest.approx(expected)
    s2 = score_design(d, OBJS[:2], trials=3, seed=0, protocol=p, randomize=r, trial_fn=toy_trial)
    assert s2.to_dataframe().equals(s.to_dataframe())


def _recording_trial(calls):
    """A fake trial_fn that records the protocol and object each trial receives."""

    def trial(design, obj, protocol=None, seed=0):
        calls.append({"obj": obj, "protocol": protocol, "seed": seed})
        return FakeTrial(0.1, "pinch")

    return trial


def test_per_pair_friction_mass_and_placement_reach_the_trial():
    from planar_sim.objects import ObjectSpec
    from planar_sim.protocol import TrialProtocol

    r = Randomization(
        friction_scale=(0.9, 1.1),
        mass_scale=(0.8, 1.2),
        placement_offset=(-0.005, 0.005),
        friction_belt_scale=(0.7, 1.3),
        friction_finger_scale=(0.7, 1.3),
        friction_ground_scale=(0.7, 1.3),
    )
    p = TrialProtocol(friction_belt=0.8, friction_finger=0.4, friction_ground=0.6, placement_offset=0.002)
    calls = []
    s = score_design(
        GripperDesign.paper_optimum(),
        ["box:50x10", "cyl:20"],
        trials=3,
        seed=4,
        protocol=p,
        randomize=r,
        trial_fn=_recording_trial(calls),
    )
    drawn = [x for o in s.objects for x in o.randomized]
    assert len(calls) == len(drawn) == 6
    for c, x in zip(calls, drawn, strict=True):  # workers=1: trials run in order
        q, obj = c["protocol"], c["obj"]
        assert isinstance(q, TrialProtocol) and isinstance(obj, ObjectSpec)
        assert q.friction_belt == pytest.approx(0.8 * x["friction_scale"] * x["friction_belt_scale"])
        assert q.friction_finger == pytest.approx(0.4 * x["friction_scale"] * x["friction_finger_scale"])
        assert q.friction_ground == pytest.approx(0.6 * x["friction_scale"] * x["friction_ground_scale"])
        assert q.placement_offset == pytest.approx(0.002 + x["placement_offset"])
        assert obj.density == pytest.approx(500.0 * x["mass_scale"])
        assert q.dt == p.dt and q.iterations == p.iterations  # nothing else changes
    # the three pairs are drawn independently
    pairs = np.array([[x[f"friction_{k}_scale"] for k in ("belt", "finger", "ground")] for x in drawn])
    assert len({tuple(row) for row in pairs}) == 6 and not np.allclose(pairs[:, 0], pairs[:, 1])
    assert [o.object for o in s.objects] == ["box:50x10", "cyl:20"]  # names stay the spec strings


def test_draws_are_deterministic_in_range_and_never_shift_each_other():
    seqs = [trial_seeds(7, i, j)[1] for i in range(3) for j in range(40)]
    full = Randomization.robust()
    a = [full.draw(q) for q in seqs]
    b = [full.draw(trial_seeds(7, i, j)[1]) for i in range(3) for j in range(40)]
    assert a == b  # same seed, same draws
    assert a[0] != a[1]
    for x in a:
        assert set(x) == {
            "mass_scale",
            "placement_offset",
            "friction_belt_scale",
            "friction_finger_scale",
            "friction_ground_scale",
        }
        assert 0.8 <= x["mass_scale"] <= 1.2 and -0.005 <= x["placement_offset"] <= 0.005
        assert all(0.7 <= x[f"friction_{k}_scale"] <= 1.3 for k in ("belt", "finger", "ground"))
    # one range alone gets the same value as in the full set: a fixed number of uniforms, fixed order
    belt_only = Randomization(friction_belt_scale=(0.7, 1.3))
    assert [belt_only.draw(q) for q in seqs] == [{"friction_belt_scale": x["friction_belt_scale"]} for x in a]
    # the first three ranges draw what they drew before the per-pair ranges existed
    old = Randomization(friction_scale=(0.5, 1.5))
    u0 = np.random.default_rng(seqs[0]).random()
    assert old.draw(seqs[0]) == {"friction_scale": 0.5 + u0}


def test_robust_default_and_round_trip():
    from analysis.scoring import ROBUST_RANDOMIZATION

    r = ROBUST_RANDOMIZATION
    assert r == Randomization.robust() and r.active and not Randomization().active
    assert r.friction_scale is None and r.mass_scale == (0.8, 1.2)
    assert r.placement_offset == (-0.005, 0.005)
    assert r.friction_belt_scale == r.friction_finger_scale == r.friction_ground_scale == (0.7, 1.3)
    assert Randomization.from_dict(json.loads(json.dumps(r.to_dict()))) == r
    with pytest.raises(UnknownKeyError, match="randomization range 'friction_palm_scale'"):
        Randomization.from_dict({"friction_palm_scale": [1, 2]})


def test_unknown_or_missing_targets_raise():
    from analysis.scoring import apply_randomization
    from planar_sim.protocol import TrialProtocol

    p = TrialProtocol()
    with pytest.raises(UnknownKeyError, match="randomization range 'density_scale'"):
        apply_randomization(p, "box:50x10", {"density_scale": 1.1})

    @dataclasses.dataclass(frozen=True)
    class NotAProtocol:
        friction_belt: float = 1.0

    with pytest.raises(TypeError, match="protocol must be a planar_sim TrialProtocol"):
        apply_randomization(NotAProtocol(), "box:50x10", {"friction_belt_scale": 1.1})
    with pytest.raises(ProtocolError, match="friction_belt <= 10"):  # the protocol's own bound, named
        apply_randomization(p.replace(friction_belt=9.0), "box:50x10", {"friction_belt_scale": 1.2})
    with pytest.raises(ProtocolError, match="placement_offset"):
        Randomization(placement_offset=(-0.2, 0.0))
    # a trial_fn without a protocol still gets one when something is randomized
    calls = []
    score_design(
        GripperDesign.paper_optimum(),
        ["box:50x10"],
        trials=1,
        randomize=Randomization(friction_ground_scale=(2.0, 2.0)),
        trial_fn=_recording_trial(calls),
    )
    assert calls[0]["protocol"].friction_ground == pytest.approx(2.0 * p.friction_ground)


def test_randomization_rejects_bad_ranges():
    with pytest.raises(ProtocolError, match="friction_scale"):
        Randomization(friction_scale=(1.5, 0.5))
    with pytest.raises(ProtocolError, match="mass_scale"):
        Randomization(mass_scale=(0.0, 1.0))


@pytest.mark.parametrize(
    "kw, field", [({"trials": 0}, "trials"), ({"seed": -1}, "seed"), ({"objects": ["sphere:3"]}, "object")]
)
def test_bad_input_names_the_field(kw, field):
    with pytest.raises(ValueError, match=field):
        score_design(GripperDesign.paper_optimum(), **{"objects": OBJS, **kw}, trial_fn=toy_trial)


def test_score_function_row():
    f = ScoreFunction(objects=tuple(OBJS), trials=2, seed=3, trial_fn=toy_trial)
    x = GripperDesign.paper_optimum().to_vector()
    y = f(x)
    s = score_design(GripperDesign.paper_optimum(), OBJS, trials=2, seed=3, trial_fn=toy_trial)
    assert len(y) == len(f.output_names) == 4 + len(OBJS)
    assert y[0] == s.score and y[3] == 0


def test_object_score_mean_nan_with_invalid():
    o = ObjectScore("cyl:8", [0.1, math.nan], ["power", "invalid"], ["x", "nan"], [1, 2])
    assert math.isnan(o.mean_lift_height) and o.mean_valid_lift_height == pytest.approx(0.1)
    ok = ObjectScore("box:50x10", [0.2, 0.4], ["pinch", "pinch"], ["fell", "fell"], [3, 4])
    s = DesignScore(GripperDesign.paper_optimum(), [o, ok], trials=2, seed=0)
    assert s.n_invalid == 1 and not s.valid
    assert math.isnan(s.score) and math.isnan(s.mean) and math.isnan(s.minimum)
    assert s.score_valid_trials["score"] == pytest.approx(1.1 * 1.3)


def test_mass_randomization_reaches_the_object_spec():
    from planar_sim.protocol import TrialProtocol

    r = Randomization(mass_scale=(0.5, 2.0))
    s = score_design(
        GripperDesign.paper_optimum(),
        ["box:50x10"],
        trials=3,
        protocol=TrialProtocol(),
        randomize=r,
        trial_fn=density_trial,
    )
    o = s.objects[0]
    for h, x in zip(o.lift_heights, o.randomized, strict=True):  # 500 kg/m^3 times the drawn factor
        assert h == pytest.approx(0.5 * x["mass_scale"])
    fr = score_design(
        GripperDesign.paper_optimum(),
        ["box:50x10"],
        trials=1,
        protocol=TrialProtocol(),
        randomize=Randomization(friction_scale=(2.0, 2.0)),
        trial_fn=toy_trial,
    )
    assert fr.valid


@pytest.mark.slow
def test_real_simulator_score_invariant_to_worker_count():
    d = GripperDesign.paper_optimum()
    objs = ["box:50x30", "cyl:20"]
    s1 = score_design(d, objs, trials=2, seed=11, workers=1)
    s2 = score_design(d, objs, trials=2, seed=11, workers=2)
    assert s1.to_dataframe().equals(s2.to_dataframe())
    np.testing.assert_equal(s1.score, s2.score)
    assert s1.protocol is not None and s1.protocol["dt"] > 0  # the protocol that ran is recorded
    for o in s1.objects:
        assert all(out in {"power", "pinch", "ejected", "dropped", "invalid"} for out in o.outcomes)


def test_object_specs_are_passed_through():
    from planar_sim.objects import parse_object

    heavy = parse_object("box:50x10", density=1500.0)
    s = score_design(GripperDesign.paper_optimum(), [heavy, "cyl:20"], trials=1, trial_fn=density_trial)
    assert [o.object for o in s.objects] == ["box:50x10", "cyl:20"]
    assert s.objects[0].lift_heights == [1.5] and s.objects[1].lift_heights == [0.5]


def _half_write(monkeypatch):
    """Make Path.write_text write half of its text and fail, like a full disk."""
    from pathlib import Path

    real = Path.write_text

    def half(self, text, *a, **k):
        real(self, text[: len(text) // 2], *a, **k)
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Path, "write_text", half)


def test_to_json_is_atomic(tmp_path, monkeypatch):
    """A write that fails half way leaves the previous file whole and no temporary file."""
    s = score_design(GripperDesign.paper_optimum(), OBJS[:1], trials=1, seed=1, trial_fn=toy_trial)
    p = tmp_path / "score.json"
    s.to_json(p)
    before = p.read_text()
    _half_write(monkeypatch)
    with pytest.raises(OSError, match="No space"):
        s.to_json(p)
    assert p.read_text() == before and json.loads(before)["seed"] == 1
    assert [q.name for q in tmp_path.iterdir()] == ["score.json"]
