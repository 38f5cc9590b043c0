"""The short version of bench/bench_engines.py: both engines on the same designs and seeds.

The full benchmark (41 designs x 7 objects x 4 seeds, bench/results/engines.md) takes minutes;
this runs 3 designs x 7 objects x 1 seed in each engine, checks that neither engine produced an
invalid trial, that the measures are computed from the runs, and the one verdict the engines
must share on an easy object: the paper design lifts the 150 x 30 mm box well off the ground
in both (Pymunk 314 mm and MuJoCo 310 mm at seed 0 when this was written; the bound is 100 mm).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from analysis.engines import engine_agreement, spearman
from tendon_model.design import DESIGN_SPACE, GripperDesign

pytest.importorskip("mujoco")
pytestmark = pytest.mark.slow


def test_short_engine_comparison():
    designs = [
        GripperDesign.paper_optimum(),
        *(GripperDesign.from_vector(x) for x in DESIGN_SPACE.sample(2, seed=5)),
    ]
    cmp = engine_agreement(designs, trials=1, noise_seed=None)
    for run in ("pymunk", "mujoco"):
        assert [s.n_invalid for s in cmp.runs[run]] == [0, 0, 0]
        assert {s.engine for s in cmp.runs[run]} == {run}
    s = cmp.summary()
    b = s["between"]
    assert b["rank"] == spearman(cmp.scores("pymunk"), cmp.scores("mujoco")) or math.isnan(b["rank"])
    same = np.mean([p == q for p, q in zip(cmp.outcomes("pymunk"), cmp.outcomes("mujoco"), strict=True)])
    assert b["outcomes"] == pytest.approx(same)
    i = cmp.objects.index("box:150x30")
    for run in ("pymunk", "mujoco"):
        assert cmp.runs[run][0].objects[i].mean_lift_height > 0.100
        assert cmp.runs[run][0].objects[i].outcomes[0] in ("pinch", "power")


def test_spearman_handles_ties_and_constants():
    assert spearman([1, 2, 3, 4], [10, 20, 30, 40]) == pytest.approx(1.0)
    assert spearman([1, 2, 3, 4], [4, 3, 2, 1]) == pytest.approx(-1.0)
    assert math.isnan(spearman([1, 1, 1], [1, 2, 3]))
    assert spearman([1, 2, float("nan"), 3, 4], [1, 2, 0, 3, 4]) == pytest.approx(1.0)
