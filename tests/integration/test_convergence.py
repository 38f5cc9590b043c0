"""Scores at the default solver settings agree with the reference settings (short convergence bench).

The full benchmark (``bench/bench_convergence.py``, ``bench/results/convergence.md``: 40 designs x 7
objects x 4 seeds) is what the defaults were chosen on. This is its short version, run in CI with
the same thresholds: 5 designs (3 from the design space, the best of the committed ``ranges2000``
study, the kind of design whose score the 10 iterations of 0.2 inflated, and one design near it) x
the paper's 7 objects x 1 seed, at ``TrialProtocol()`` and ``TrialProtocol().reference()``.
"""

from __future__ import annotations

import json
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pytest

from analysis.convergence import LIFT_MIN, OUTCOME_MIN, RANK_MIN, meets, solver_convergence
from planar_sim.objects import PAPER_OBJECTS
from tendon_model.design import DESIGN_SPACE, GripperDesign

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def short_convergence():
    best = GripperDesign.from_mm(
        **json.loads((ROOT / "studies" / "ranges2000_summary.json").read_text())["best_params"]
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Sobol balance warning for n not a power of 2
        X = list(DESIGN_SPACE.sample(3, seed=11)) + list(DESIGN_SPACE.around(best, 2, seed=0))
    designs = [GripperDesign.from_vector(x) for x in X]
    with ProcessPoolExecutor(2) as pool:
        return solver_convergence(designs, PAPER_OBJECTS, trials=1, executor=pool)


@pytest.mark.slow
def test_default_solver_settings_rank_designs_and_end_trials_as_the_reference(short_convergence):
    res = short_convergence
    s = res.summary()
    assert res.invalid("default") == 0 and res.invalid("reference") == 0
    # over 5 designs rho is a multiple of 0.05: 0.9 is one swap of two neighbours (here the study's
    # best and the design next to it, 22.0 and 20.6 at the defaults); meets() allows for round-off
    assert meets(s["rank_correlation"], RANK_MIN), s
    assert meets(s["outcome_agreement"], OUTCOME_MIN), s


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="open: mean lifts agree within 15% or 20 mm for 80% of the pairs here and 78.6% in the full "
    "benchmark (bench/results/convergence.md), short of the 85% target; the defaults agree with "
    "themselves over other seeds on only 74.3% (bench/results/convergence_noise.md): with 4 trials "
    "per object the target is below the noise floor",
)
def test_default_solver_settings_give_the_reference_mean_lifts(short_convergence):
    s = short_convergence.summary()
    assert meets(s["lift_agreement"], LIFT_MIN), s
