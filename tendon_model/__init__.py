"""The hand as equations: design parameters, tendon transmission, kinematics, statics.

This package imports no simulator and no optimizer. Units are SI throughout.
"""

from __future__ import annotations

from .compiled import (
    ScalarModel,
    SliderState,
    actuation_from_tensions,
    actuation_torques,
    casadi_functions,
    design_derivatives,
    design_vector,
    joint_torques,
    passive_torques,
    scalar_model,
    slider_state,
    variant_of,
)
from .design import (
    DESIGN_SPACE,
    NAMED_DESIGNS,
    OPTIMIZED,
    DesignBatch,
    DesignSpace,
    GripperDesign,
    load_design,
    named_design,
    save_design,
)
from .errors import CrawlergripError, DesignError, UnknownKeyError
from .kinematics import (
    FingerPoints,
    aperture,
    aperture_parallel,
    contact_jacobian,
    dp_inner_point,
    finger_points,
    fingertip_height,
    initial_pose,
    link_angles,
    link_point,
    palm_height_for_tip_clearance,
    pp_inner_point,
)
from .symbolic import Variant

__all__ = [
    "DESIGN_SPACE",
    "NAMED_DESIGNS",
    "OPTIMIZED",
    "CrawlergripError",
    "DesignBatch",
    "DesignError",
    "DesignSpace",
    "FingerPoints",
    "GripperDesign",
    "ScalarModel",
    "SliderState",
    "UnknownKeyError",
    "Variant",
    "actuation_from_tensions",
    "actuation_torques",
    "aperture",
    "aperture_parallel",
    "casadi_functions",
    "contact_jacobian",
    "design_derivatives",
    "design_vector",
    "dp_inner_point",
    "finger_points",
    "fingertip_height",
    "initial_pose",
    "joint_torques",
    "link_angles",
    "link_point",
    "load_design",
    "named_design",
    "palm_height_for_tip_clearance",
    "passive_torques",
    "pp_inner_point",
    "save_design",
    "scalar_model",
    "slider_state",
    "variant_of",
]
