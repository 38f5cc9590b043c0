"""Whole trials: they run, classify, repeat bit for bit, and flag unphysical runs."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from planar_sim.protocol import TrialProtocol
from planar_sim.result import OUTCOMES, TRACE_FIELDS, TrialResult
from planar_sim.trial import run_trial
from tendon_model.design import GripperDesign

PAPER = GripperDesign.paper_optimum()


@pytest.fixture(scope="module")
def box_result() -> TrialResult:
    return run_trial(PAPER, "box:50x30", seed=3, trace=True)


def test_trial_runs_end_to_end(box_result):
    r = box_result
    assert r.outcome in OUTCOMES and r.valid
    assert 0.0 <= r.lift_height <= TrialProtocol().lift_cap
    assert r.seed == 3 and r.dt == TrialProtocol().dt and r.iterations == TrialProtocol().iterations
    assert {"pymunk", "numpy", "python"} <= set(r.versions)
    assert r.contacts, "a 50x30 box between the fingers is touched at the end of closing"
    assert set(r.traces) == set(TRACE_FIELDS)
    assert r.traces["t"].shape == r.traces["theta_M1"].shape


def test_modes_appear_in_order_during_closing(box_result):
    """Slider modes a -> b -> c; with a loaded crawler the slider yields no earlier than at T_pt.

    The box's impact on the belt at about 0.2 s lifts the slider tension over T_m for a moment,
    so the first mode-b step can come at 21-22 N (measured 21.7 N at the default settings and
    21.1 N at the reference, both with a slider travel of at most 0.16 mm); the slider's real
    travel starts after the free switch at T_pt (0.5 mm at 27 N).
    """
    mt = box_result.mode_times
    assert "b" in mt and "c" in mt and mt["b"] < mt["c"]
    ramp = TrialProtocol().ramp_time
    t = box_result.traces["t"]
    before = box_result.traces["x_s"][t * PAPER.T_max / ramp < PAPER.T_pt - 1.0]
    assert before.max() < 0.5e-3
    assert box_result.slider_travel == pytest.approx(PAPER.x_max, rel=1e-6)


def test_same_inputs_same_result_bit_for_bit(box_result):
    again = run_trial(PAPER, "box:50x30", seed=3, trace=True)
    assert again.fingerprint() == box_result.fingerprint()


def test_seed_changes_the_disturbance_only_after_closing():
    a = run_trial(PAPER, "cyl:20", seed=0, trace=True)
    b = run_trial(PAPER, "cyl:20", seed=1, trace=True)
    n = int(np.searchsorted(a.traces["t"], a.closing_time))
    np.testing.assert_array_equal(a.traces["theta_M1"][:n], b.traces["theta_M1"][:n])
    assert a.fingerprint() != b.fingerprint()


def test_same_result_in_another_process():
    code = (
        "from planar_sim.trial import run_trial; import json;"
        "r = run_trial('paper', 'cyl:20', seed=2);"
        "d = r.to_dict(traces=False); d.pop('wall_time'); print(json.dumps(d, sort_keys=True))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    here = run_trial("paper", "cyl:20", seed=2).to_dict(traces=False)
    here.pop("wall_time")
    assert json.loads(out) == json.loads(json.dumps(here, sort_keys=True))


def test_json_round_trip(box_result, tmp_path):
    text = box_result.to_json(tmp_path / "r.json", traces=True)
    back = TrialResult.from_dict(json.loads(text))
    assert back.lift_height == box_result.lift_height and back.outcome == box_result.outcome
    np.testing.assert_array_equal(back.traces["theta_c"], box_result.traces["theta_c"])


def test_unphysical_run_is_invalid_and_not_scored():
    """A joint-gap bound below Pymunk's normal joint slack flags the run as invalid."""
    r = run_trial(PAPER, "cyl:20", TrialProtocol(max_joint_gap=1e-9), seed=0)
    assert r.outcome == "invalid" and r.lift_height == 0.0
    assert "joint" in r.invalid_reason and r.ended_by == "invalid"


def test_no_object_grasp_is_not_scored():
    """A tiny 8 mm cylinder under a hand that never closes (no tension) is not grasped."""
    r = run_trial(PAPER, "cyl:8", TrialProtocol(fixed_tension=0.0, ramp_time=0.05, hold_max=0.02), seed=0)
    assert r.outcome in ("dropped", "ejected") and r.lift_height == 0.0


def test_power_grasp_is_classified_by_proximal_contact():
    """Both branches of the outcome rule, on trials known to end in each (found by a Sobol search).

    Design 46 of ``DESIGN_SPACE.sample(64, seed=3)`` wraps cyl:20 onto a proximal
    phalanx at the 0.3 defaults (design 5 did at 10 iterations; 17, 26, 46 and 53 do
    now); the paper design pinches it between the distal phalanges. A rule that
    always answered one outcome, or ignored the proximal contact, fails one of the two.
    """
    from tendon_model import DESIGN_SPACE

    wrapping = GripperDesign.from_vector(DESIGN_SPACE.sample(64, seed=3)[46])
    power = run_trial(wrapping, "cyl:20", seed=0)
    pinch = run_trial(PAPER, "cyl:20", seed=0)
    assert power.valid and pinch.valid
    assert power.outcome == "power" and power.power_grasp
    assert {"PP1", "PP2", "palm"} & set(power.contacts)
    assert pinch.outcome == "pinch" and not pinch.power_grasp
    assert not {"PP1", "PP2", "palm"} & set(pinch.contacts)
    assert power.lift_height > 0 and pinch.lift_height > 0


def test_to_json_is_atomic(box_result, tmp_path, monkeypatch):
    """A write that fails half way leaves the previous file whole and no temporary file."""
    from pathlib import Path

    p = tmp_path / "r.json"
    box_result.to_json(p)
    before = p.read_text()
    real = Path.write_text

    def half(self, text, *a, **k):
        real(self, text[: len(text) // 2], *a, **k)
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Path, "write_text", half)
    with pytest.raises(OSError, match="No space"):
        box_result.to_json(p)
    assert p.read_text() == before and json.loads(before)["seed"] == 3
    assert [q.name for q in tmp_path.iterdir()] == ["r.json"]


@pytest.mark.parametrize("seed", [-1, 1.5, float("nan"), float("inf"), True, "3", None])
def test_bad_seed_names_the_field(seed):
    from tendon_model.errors import ArgumentError

    with pytest.raises(ArgumentError, match=r"seed=.* violates seed >= 0 \(an integer\)") as e:
        run_trial(PAPER, "cyl:20", TrialProtocol(ramp_time=0.01, hold_max=0.0, lift=False), seed=seed)
    assert e.value.field == "seed"


def test_integer_valued_seeds_are_accepted():
    from planar_sim.trial import check_seed

    assert check_seed(3) == 3 and check_seed(np.int64(7)) == 7 and check_seed(4.0) == 4
    assert type(check_seed(np.int64(7))) is int


def test_literal_stopper_is_refused():
    """The simulator's stopper is a constraint: the literal eq. 8 reading cannot be simulated."""
    from tendon_model.errors import CrawlergripError

    with pytest.raises(CrawlergripError, match="literal_stopper=True cannot be simulated.*constraint"):
        run_trial(PAPER.replace(literal_stopper=True), "cyl:20", seed=0)
