"""Sensitivity of the statics metrics and of the simulated score to the design parameters.

Local (:mod:`.local`)
    :func:`local_sensitivity` gives the elasticities ``d ln m / d ln x`` (the
    percentage change of metric m per percent change of parameter x) of every
    statics metric with respect to every design parameter at one design, by
    central finite differences (one-sided, second order, at a bound such as
    the paper's ``r_I = R_I - delta``), or exactly from the CasADi forms of
    :func:`tendon_model.statics.casadi_statics` where they describe the metric
    (grasp forces, aperture, switch tensions). :func:`friction_sensitivity`
    gives the change of every metric per unit of each transmission-friction
    constant.

Global (:mod:`.global_`)
    :func:`sobol_indices` (SALib's Saltelli/Sobol sampling and analysis: first
    and total order with bootstrap confidence intervals) and :func:`morris`
    (elementary effects) of any X -> Y function over a parameter space. Both
    sample the unit cube and map it with the space's ``from_unit``, so for
    :data:`~tendon_model.design.DESIGN_SPACE` the ``r_I <= R_I - delta``
    bound is respected; the inputs the indices refer to are then the unit
    coordinates, i.e. for ``r_I`` its fraction of its dependent range
    ``[4 mm, R_I - delta]``. Morris effects are per full range of a coordinate.
    :func:`score_morris` screens the simulated score.

Test functions (:mod:`.test_functions`)
    The Ishigami function (:func:`ishigami`) runs through the very same code
    path as the metrics and the score; :func:`ishigami_indices` are its
    analytic indices.

The statics metrics as a function of the design vector: :class:`MetricFunction` (:mod:`.metrics`).
"""

from __future__ import annotations

from .global_ import (
    MORRIS_ARRAYS,
    SOBOL_ARRAYS,
    BoxSpace,
    MorrisResult,
    SobolResult,
    morris,
    score_morris,
    sobol_indices,
)
from .local import (
    DERIVATIVE_METHODS,
    FRICTION_STEPS,
    LocalSensitivity,
    design_constants,
    fd_gradient,
    friction_sensitivity,
    local_sensitivity,
    symbolic_gradients,
)
from .metrics import MetricFunction, metric_names
from .test_functions import ISHIGAMI_SPACE, ishigami, ishigami_indices

__all__ = [
    "DERIVATIVE_METHODS",
    "FRICTION_STEPS",
    "ISHIGAMI_SPACE",
    "MORRIS_ARRAYS",
    "SOBOL_ARRAYS",
    "BoxSpace",
    "LocalSensitivity",
    "MetricFunction",
    "MorrisResult",
    "SobolResult",
    "design_constants",
    "fd_gradient",
    "friction_sensitivity",
    "ishigami",
    "ishigami_indices",
    "local_sensitivity",
    "metric_names",
    "morris",
    "score_morris",
    "sobol_indices",
    "symbolic_gradients",
]
