"""The hand as equations: design parameters, tendon transmission, kinematics, statics.

This package imports no simulator and no optimizer. Units are SI throughout.
"""

from __future__ import annotations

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

__all__ = [
    "DESIGN_SPACE",
    "NAMED_DESIGNS",
    "OPTIMIZED",
    "CrawlergripError",
    "DesignBatch",
    "DesignError",
    "DesignSpace",
    "GripperDesign",
    "UnknownKeyError",
    "load_design",
    "named_design",
    "save_design",
]
