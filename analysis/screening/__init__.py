"""Screening of the design space by the quasi-static model, before any simulation.

:func:`screen` samples :data:`~tendon_model.design.DESIGN_SPACE` (scrambled
Sobol or Latin hypercube, seeded), computes the statics design metrics
(:func:`tendon_model.statics.design_metrics`) of every sample, marks each
design feasible or not by the named rules of :class:`FeasibilityRules`, and
ranks the feasible designs by a quasi-static objective
(:class:`QuasiStaticObjective`). The ranked designs are the warm start of an
optimization study (:meth:`ScreeningResult.top`). :func:`refine` then climbs
the same objective by gradient (CasADi + IPOPT) from the best screened points
under the same constraints.

Feasibility rules (each failure is named per design):

==================  ===========================================================
``grasp_force``     ``grasp_force_min >= min_grasp_force`` (default 20 N, the
                    prototype's measured level at T_max = 100 N)
``aperture``        ``aperture_rest > max_object_width + aperture_clearance``
                    (defaults 150 mm and 10 mm)
``switch_range``    ``0 < T_switch_b < T_switch_c < T_max``: both crawler mode
                    switches inside the motor's range
``no_ejection``     ``ejection_free_fraction >= min_ejection_free_fraction``
``crawler_band``    ``draw_in_band_width > min_band_width`` (default 0 N)
==================  ===========================================================

A rule whose metric is NaN fails (nothing unknown passes).

Modules: :mod:`.rules` (the rules and the objective), :mod:`.metrics` (statics
metrics of many designs), :mod:`.sample` (:func:`screen` and
:class:`ScreeningResult`), :mod:`.refine` (IPOPT refinement) and :mod:`.io`
(tables on disk).
"""

from __future__ import annotations

from .io import read_table, table_unit, write_table
from .metrics import METRICS_CHUNK, batch_metrics, compute_metrics, default_metrics_fn, metrics_dict
from .refine import RefinementResult, refine, smooth_objective
from .rules import RULE_NAMES, FeasibilityRules, QuasiStaticObjective, apply_rules
from .sample import SAMPLING_METHODS, ScreeningResult, screen

__all__ = [
    "METRICS_CHUNK",
    "RULE_NAMES",
    "SAMPLING_METHODS",
    "FeasibilityRules",
    "QuasiStaticObjective",
    "RefinementResult",
    "ScreeningResult",
    "apply_rules",
    "batch_metrics",
    "compute_metrics",
    "default_metrics_fn",
    "metrics_dict",
    "read_table",
    "refine",
    "screen",
    "smooth_objective",
    "table_unit",
    "write_table",
]
