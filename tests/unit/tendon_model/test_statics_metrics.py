"""design_metrics: names, shapes, paper-design reference values, batch = singles."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from tendon_model.design import DESIGN_SPACE, DesignBatch, GripperDesign
from tendon_model.statics import METRICS, design_metrics

PAPER = GripperDesign.paper_optimum()


def test_columns_are_the_declared_metrics_with_units():
    m = design_metrics(PAPER)
    assert list(m.keys()) == list(METRICS)
    assert all(isinstance(u, str) and isinstance(t, str) and t for u, t in METRICS.values())
    df = m.to_dataframe()
    assert isinstance(df, pd.DataFrame) and df.shape == (1, len(METRICS))
    assert m.units["aperture_rest"] == "m"
    with pytest.raises(KeyError, match="metric"):
        m["no_such_metric"]


def test_paper_design_reference_values():
    r = design_metrics(PAPER).row(0)
    # Hand formulas from SPEC: rest aperture l_M + 2*l_P*cos(pi/6) - t; switches T_pt and T_pt + k_s*x_max.
    rest = PAPER.l_M + 2 * PAPER.l_P * math.cos(math.pi / 6) - PAPER.link_thickness
    assert r["aperture_rest"] == pytest.approx(rest, rel=1e-12)
    assert r["aperture_margin"] == pytest.approx(rest - 0.150, rel=1e-12)
    assert r["T_switch_b"] == pytest.approx(24.0, rel=1e-9)
    assert r["T_switch_c"] == pytest.approx(24.0 + 3100.0 * 0.020, rel=1e-9)
    assert r["switch_margin"] == pytest.approx(100.0 - 86.0, rel=1e-7)
    # Coordinator's estimate ~48-52 N at 100 N over the object widths.
    assert 44 < r["grasp_force_min"] < r["grasp_force_max"] < 54
    assert r["closing_onset_tension"] == pytest.approx(1.4929, rel=1e-3)
    assert r["ip_flexion_onset_tension"] == math.inf  # DPs meet before the stopper releases
    assert r["stopper_holds_all"] and r["converged"]
    assert 0 < r["draw_in_band_low"] < r["draw_in_band_high"] <= 100.0


def test_batch_equals_singles_and_chunking_does_not_matter():
    b = DesignBatch.from_vectors(DESIGN_SPACE.sample(8, seed=7))
    mb = design_metrics(b, chunk=4)
    m1 = design_metrics(b, chunk=100)
    for k in METRICS:
        np.testing.assert_array_equal(mb[k], m1[k])
    for i in (0, 7):
        row = design_metrics(b[i]).row(0)
        for k, v in row.items():
            assert mb[k][i] == pytest.approx(v, rel=1e-9, abs=1e-12), k


def test_no_nan_over_a_sample_of_the_design_space():
    b = DesignBatch.from_vectors(DESIGN_SPACE.sample(256, seed=11))
    m = design_metrics(b)
    for k, v in m.to_dict().items():
        assert not np.isnan(v.astype(float)).any(), k
    assert m["converged"].all()
