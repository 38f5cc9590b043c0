"""The hand as equations: design parameters, tendon transmission, kinematics, statics.

This package imports no simulator and no optimizer. Units are SI throughout.

The public names are loaded on first use (PEP 562), so importing one module of
the package (say, the simulator's fast path) does not import the others and
their heavy dependencies.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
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
    from .errors import ArgumentError, CrawlergripError, DesignError, ProtocolError, UnknownKeyError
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
    "ArgumentError",
    "DesignError",
    "ProtocolError",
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

# public name -> the submodule that defines it
_LAZY: dict[str, str] = {
    "CrawlergripError": "errors",
    "DESIGN_SPACE": "design",
    "DesignBatch": "design",
    "ArgumentError": "errors",
    "DesignError": "errors",
    "ProtocolError": "errors",
    "DesignSpace": "design",
    "FingerPoints": "kinematics",
    "GripperDesign": "design",
    "NAMED_DESIGNS": "design",
    "OPTIMIZED": "design",
    "ScalarModel": "scalar",
    "SliderState": "compiled",
    "UnknownKeyError": "errors",
    "Variant": "symbolic",
    "actuation_from_tensions": "compiled",
    "actuation_torques": "compiled",
    "aperture": "kinematics",
    "aperture_parallel": "kinematics",
    "casadi_functions": "compiled",
    "contact_jacobian": "kinematics",
    "design_derivatives": "compiled",
    "design_vector": "compiled",
    "dp_inner_point": "kinematics",
    "finger_points": "kinematics",
    "fingertip_height": "kinematics",
    "initial_pose": "kinematics",
    "joint_torques": "compiled",
    "link_angles": "kinematics",
    "link_point": "kinematics",
    "load_design": "design",
    "named_design": "design",
    "palm_height_for_tip_clearance": "kinematics",
    "passive_torques": "compiled",
    "pp_inner_point": "kinematics",
    "save_design": "design",
    "scalar_model": "scalar",
    "slider_state": "compiled",
    "variant_of": "compiled",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
