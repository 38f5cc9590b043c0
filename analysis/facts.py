"""JSON-ready facts about one design: the quantities that follow from it and its statics summary.

``crawlergrip design show`` prints :func:`derived_quantities` and ``crawlergrip
statics`` prints :func:`statics_report`; both are plain dicts (lengths in mm,
forces in N where the key says so, SI otherwise) that a notebook can use too.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from tendon_model.compiled import actuation_from_tensions
from tendon_model.design import GripperDesign
from tendon_model.errors import ArgumentError
from tendon_model.kinematics import aperture, initial_pose
from tendon_model.statics import (
    METRIC_WIDTHS,
    METRICS,
    PAPER_BOXES,
    box_reach,
    design_metrics,
    parallel_grasp,
)

from ._util import json_safe

__all__ = ["TENSION_FACTOR_MAX", "derived_quantities", "statics_report"]

#: ``tension`` of :func:`statics_report` may be at most this many times the design's own ``T_max``.
TENSION_FACTOR_MAX = 10.0


def derived_quantities(design: GripperDesign) -> dict[str, dict[str, Any]]:
    """Quantities that follow from a design, each with a value, a unit and an explaining label.

    Moment arms are read from the compiled eq. 1 (torque per newton of
    tension) at the initial pose, so they are the model's own numbers.

    Parameters
    ----------
    design : GripperDesign
        The design.

    Returns
    -------
    dict
        Name -> ``{"value": float, "unit": str, "label": str}``; lengths in mm, tensions in N.
    """
    q0 = initial_pose(design)
    per_Tm = actuation_from_tensions(design, q0, 1.0, 0.0)
    per_Ts = actuation_from_tensions(design, q0, 0.0, 1.0)
    s = math.sqrt(1 + math.sin(design.theta_ofs))
    mm = 1e3
    return {
        "r_M": {"value": design.r_M * mm, "unit": "mm", "label": "MP pulley radius r_M = R_M - delta"},
        "arm_MP1": {
            "value": per_Tm[0] * mm,
            "unit": "mm",
            "label": "finger 1 MP arm at extension, R_M + r_M (direct run + pulley)",
        },
        "arm_IP1": {
            "value": per_Tm[1] * mm,
            "unit": "mm",
            "label": f"finger 1 IP arm at the initial pose, R_I*sqrt(1+sin theta_ofs) - r_I "
            f"(sqrt(...) = {s:.4f})",
        },
        "arm_MP2_Tm": {
            "value": per_Tm[2] * mm,
            "unit": "mm",
            "label": "finger 2 MP arm of T_m at extension, R_M (direct run)",
        },
        "arm_IP2_Tm": {
            "value": per_Tm[3] * mm,
            "unit": "mm",
            "label": "finger 2 IP arm of T_m at the initial pose, R_I*sqrt(1+sin theta_ofs)",
        },
        "arm_MP2_Ts": {"value": per_Ts[2] * mm, "unit": "mm", "label": "finger 2 MP arm of T_s, +r_M"},
        "arm_IP2_Ts": {"value": per_Ts[3] * mm, "unit": "mm", "label": "finger 2 IP arm of T_s, -r_I"},
        **_switch_quantities(design),
        "initial_aperture": {
            "value": float(aperture(design, q0)) * mm,
            "unit": "mm",
            "label": "gap between the DP inner faces at the start, l_M + 2 l_P cos(pi/6) - t",
        },
        "x_ofs": {
            "value": -design.r_I * design.theta_ofs * mm,
            "unit": "mm",
            "label": "slider offset x_ofs = -r_I*theta_ofs (x_t = 0 at the start)",
        },
    }


def _switch_quantities(design: GripperDesign) -> dict[str, dict[str, Any]]:
    """The unloaded switch tensions: the closed form without friction, else the statics with it, N."""
    if design.mu_t == 0 and design.F_sl == 0:
        Tb, Tc = design.T_pt, design.T_pt + design.k_s * design.x_max
        how_b, how_c = ": T_pt", ": T_pt + k_s*x_max"
    else:
        from tendon_model.statics._model import as_paired
        from tendon_model.statics.modes import free_switch_tensions

        b, c = free_switch_tensions(as_paired(design, "closing")[0])
        Tb, Tc = float(b[0]), float(c[0])
        how_b = how_c = " with the design's friction, closing (statics: T_s = T_m*a_m/a_s, T_pt + F_sl)"
    return {
        "T_switch_ab": {
            "value": Tb,
            "unit": "N",
            "label": f"T_m at which the slider starts to move (mode a -> b), unloaded crawler{how_b}",
        },
        "T_switch_bc": {
            "value": Tc,
            "unit": "N",
            "label": f"T_m at which the slider reaches its end (mode b -> c){how_c}",
        },
        "reaches_mode_c": {
            "value": float(Tc <= design.T_max),
            "unit": "bool",
            "label": "mode c is reached within T_max (1 = yes)",
        },
    }


def statics_report(design: GripperDesign, tension: float | None = None) -> dict[str, Any]:
    """Metrics and the parallel-grasp force table of one design, JSON-ready (SI values).

    Parameters
    ----------
    design : GripperDesign
        The design.
    tension : float, optional
        Replaces ``T_max``, N; ``0 < tension <= TENSION_FACTOR_MAX * design.T_max``.

    Returns
    -------
    dict
        ``{"T_max_N", "metrics": {name: {"value", "unit", "description"}},
        "parallel_grasp": [{"width_mm", "force_N", "stopper_holds"}],
        "box_reach": [{"box", "rise_needed_mm", "touches", "travel_mm", "transmittable", "balanced",
        "reachable"}]}`` (the paper's boxes, :func:`tendon_model.statics.box_reach`); ``inf`` as the
        string "inf".
    """
    if tension is not None:
        if not (tension > 0 and math.isfinite(tension)):
            raise ArgumentError("--tension", tension, "must be a finite tension > 0 N")
        cap = TENSION_FACTOR_MAX * design.T_max
        if tension > cap:
            raise ArgumentError(
                "--tension",
                tension,
                f"must be <= {cap:g} N ({TENSION_FACTOR_MAX:g} x the design's T_max = {design.T_max:g} N)",
            )
        design = design.replace(T_max=float(tension))
    m = design_metrics(design).row(0)
    metrics = {
        k: {"value": json_safe(v), "unit": METRICS[k][0], "description": METRICS[k][1]} for k, v in m.items()
    }
    pg = parallel_grasp(design, np.array(METRIC_WIDTHS), design.T_max)
    table = [
        {"width_mm": w * 1e3, "force_N": float(f), "stopper_holds": bool(h)}
        for w, f, h in zip(METRIC_WIDTHS, pg.force, pg.stopper_holds, strict=True)
    ]
    br = box_reach(design, boxes=PAPER_BOXES)
    reach = [
        {
            "box": f"box:{w * 1e3:.0f}x{h * 1e3:.0f}",
            "rise_needed_mm": float(br.rise_needed[j]) * 1e3,
            "touches": str(br.touches[j]),
            "travel_mm": float(br.travel[j]) * 1e3,
            "transmittable": bool(br.transmittable[j]),
            "balanced": bool(br.balanced[j]),
            "reachable": bool(br.reachable[j]),
        }
        for j, (w, h) in enumerate(PAPER_BOXES)
    ]
    return {"T_max_N": design.T_max, "metrics": metrics, "parallel_grasp": table, "box_reach": reach}
