"""Friction constants in the sensitivity analysis."""

from __future__ import annotations

import pytest

from analysis.sensitivity import friction_sensitivity
from tendon_model.design import GripperDesign


def test_friction_sensitivity_by_hand():
    res = friction_sensitivity(GripperDesign.paper_optimum(), ["grasp_force_min", "T_switch_b", "T_switch_c"])
    # Without capstan friction an unloaded belt has T_s = T_m: the slider's friction shifts both
    # switches by exactly its force (docs/model.md), so the derivative is 1 N/N.
    assert res["F_sl"]["T_switch_b"] == pytest.approx(1.0, abs=1e-6)
    assert res["F_sl"]["T_switch_c"] == pytest.approx(1.0, abs=1e-6)
    assert res["mu_t"]["grasp_force_min"] < 0 and res["tau_f"]["grasp_force_min"] < 0
    assert res["mu_t"]["T_switch_b"] > 0


def test_friction_steps_are_checked():
    from tendon_model.errors import ArgumentError, UnknownKeyError

    with pytest.raises(ArgumentError, match="F_sl"):
        friction_sensitivity(GripperDesign.paper_optimum(), ["T_switch_b"], {"F_sl": 0.0})
    with pytest.raises(UnknownKeyError, match="friction constant"):
        friction_sensitivity(GripperDesign.paper_optimum(), ["T_switch_b"], {"k_s": 1.0})
