"""Quasi-static model of the hand: closing, grasp forces, modes, contacts, crawler capacity, metrics.

Everything here is an equilibrium of the compiled model
(:mod:`tendon_model.compiled`: eq. 1 and the springs) with the stops written
as explicit unilateral constraints (MP hard stop, parallel-link stopper,
finger-finger contact, the MP and IP range stops), solved by active sets; no
stiff penalty gains. All functions take a :class:`~tendon_model.design.GripperDesign` or a
:class:`~tendon_model.design.DesignBatch` and are vectorized over designs.
SI units throughout. See ``docs/statics.md``.

Modules: :mod:`.closing` (free closing), :mod:`.parallel` (its stopper-held
path), :mod:`.grasp` (parallel grasp),
:mod:`.modes` (slider modes), :mod:`.contacts` (enveloping contact forces,
ejection map), :mod:`.crawler` (draw-in band),
:mod:`.precision` (precision-grasp band), :mod:`.reach` (draw-in needed to
reach a PP), :mod:`.metrics` (one row per design), :mod:`.widths` (the default grasp widths),
:mod:`.problem` (the constrained equilibrium problem), :mod:`.solvers` (active-set
equilibrium, three backends),
:mod:`.thin` (the thin-object limit),
:mod:`.smooth` (the parallel-grasp balance as one smooth CasADi Function, for gradients).
"""

from __future__ import annotations

from .closing import FreeClosingResult, ParallelPath, free_closing, parallel_path
from .contacts import GRASP_STATES, Contact, ContactForces, GraspStateMap, contact_forces, grasp_state_map
from .crawler import CrawlerBand, balanced_force, crawler_band
from .grasp import ParallelGraspResult, parallel_grasp
from .metrics import (
    METRIC_WIDTHS,
    METRICS,
    OPTIONAL_METRICS,
    STOPPER_CONTACT_FRACTION,
    DesignMetrics,
    design_metrics,
)
from .modes import ModeCurve, free_switch_tensions, mode_curve
from .precision import PRECISION_WIDTH, PrecisionBand, precision_band
from .reach import PAPER_BOXES, BoxReach, box_reach
from .smooth import SMOOTH_OUTPUTS, casadi_statics
from .solvers import CONSTRAINTS, CRAWLER_MODES, SOLVERS, Equilibrium
from .thin import ThinPlateLimit, thin_plate_limit, wedge_capacity

__all__ = [
    "CONSTRAINTS",
    "CRAWLER_MODES",
    "GRASP_STATES",
    "METRICS",
    "METRIC_WIDTHS",
    "OPTIONAL_METRICS",
    "PAPER_BOXES",
    "PRECISION_WIDTH",
    "SMOOTH_OUTPUTS",
    "SOLVERS",
    "STOPPER_CONTACT_FRACTION",
    "BoxReach",
    "Contact",
    "ContactForces",
    "CrawlerBand",
    "DesignMetrics",
    "Equilibrium",
    "FreeClosingResult",
    "GraspStateMap",
    "ModeCurve",
    "ParallelGraspResult",
    "ParallelPath",
    "PrecisionBand",
    "balanced_force",
    "ThinPlateLimit",
    "box_reach",
    "casadi_statics",
    "contact_forces",
    "crawler_band",
    "design_metrics",
    "free_closing",
    "free_switch_tensions",
    "grasp_state_map",
    "mode_curve",
    "thin_plate_limit",
    "wedge_capacity",
    "parallel_grasp",
    "parallel_path",
    "precision_band",
]
