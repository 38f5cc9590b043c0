"""The thin-object limit (tendon_model.statics.thin) against its closed form, and against simulated sweeps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tendon_model import DESIGN_SPACE, GripperDesign
from tendon_model.statics import design_metrics, thin_plate_limit, wedge_capacity
from tendon_model.statics.thin import TIP_CLEARANCE

PAPER = GripperDesign.paper_optimum()


def test_light_plate_limit_is_the_friction_angle_of_the_weaker_tip():
    # A weightless plate: phi* = atan(min(mu_f, mu_b)), t* = c + r (1 - sin(phi*)), whatever H.
    for r in (0.002, 0.008, 0.012):
        d = PAPER.replace(tip_radius=r)
        res = thin_plate_limit(d, "default", depth=1e-9)  # a plate of no weight
        phi = math.atan(0.5)
        assert res.phi[0] == pytest.approx(phi, rel=1e-9)
        assert res.thickness[0] == pytest.approx(TIP_CLEARANCE + r * (1 - math.sin(phi)), rel=1e-9)
    # the belt's friction decides when it is the weaker one
    res = thin_plate_limit(PAPER, "default", depth=1e-9, mu_finger=0.9, mu_belt=0.3)
    assert res.phi[0] == pytest.approx(math.atan(0.3), rel=1e-9)


def test_weight_against_grasp_force_balance_at_the_root():
    # At the limit each tip carries half the weight: H tan(lambda_min - phi) = m g / 2.
    res = thin_plate_limit(PAPER, "steel")
    t, H = res.thickness[0], res.grasp_force[0]
    m = 7850.0 * 0.150 * t * 0.100
    assert H * wedge_capacity(t, PAPER.tip_radius, TIP_CLEARANCE, 0.3, 0.7) == pytest.approx(
        m * 9.81 / 2, rel=1e-6
    )
    # a weaker squeeze needs a thicker plate (closer to the flat face)
    weak = thin_plate_limit(PAPER, "steel", grasp_force=H / 20)
    assert weak.thickness[0] > t
    assert thin_plate_limit(PAPER, "steel", grasp_force=1e-3).thickness[0] == math.inf


def test_vectorized_in_designs_and_in_design_metrics():
    designs = [PAPER.replace(tip_radius=r) for r in (0.002, 0.004, 0.008)]
    from tendon_model.design import DesignBatch

    batch = DesignBatch.from_designs(designs)
    res = thin_plate_limit(batch, "rubber")
    one = [thin_plate_limit(d, "rubber").thickness[0] for d in designs]
    assert np.allclose(res.thickness, one) and np.all(np.diff(res.thickness) > 0)
    m = design_metrics(batch, plate="rubber")
    assert np.allclose(m["thin_plate_min"], one) and m.units["thin_plate_min"] == "m"
    assert "thin_plate_min" not in design_metrics(batch).keys()


def test_curled_tips_and_too_wide_plates_have_no_limit():
    # A design whose stopper releases on the free-closing path while still wider than the plate.
    for x in DESIGN_SPACE.sample(16, seed=3):
        d = GripperDesign.from_vector(x)
        from tendon_model.statics import parallel_path

        if parallel_path(d).end_state[0] == "ip_flexion":
            res = thin_plate_limit(d, length=0.100)
            assert not res.parallel[0] and res.thickness[0] == math.inf
            break
    else:
        pytest.fail("no design of the sample releases its stopper first")
    assert thin_plate_limit(PAPER, length=0.400).thickness[0] == math.inf  # wider than the hand


@pytest.mark.slow
@pytest.mark.parametrize("r_mm", [2, 8])
def test_metric_within_one_sweep_step_of_the_simulated_limit(r_mm):
    # bench/bench_thin_limit.py's comparison on two of its designs (7 of its 10 meet it).
    from analysis.prototype import thin_limit_sweep

    d = PAPER.replace(tip_radius=r_mm * 1e-3)
    ts = [k * 1e-3 for k in range(1, 13)]
    sim = thin_limit_sweep(d, "default", ts, length=0.100).limit
    metric = thin_plate_limit(d, "default", length=0.100).thickness[0]
    point = next(t for t in ts if t >= metric)
    assert abs(point - sim) <= 1.0001e-3, (metric, point, sim)
