"""What users do with the model and the simulator: scores, batches, screening,
sensitivity, studies, reports and the command line.

``analysis.__all__`` is the documented surface (the README, docs/ and the
notebooks import from here); everything else is plumbing of the submodules:

- Scores of a design (eq. 11) over an object set (``analysis.scoring``): ``score_design``,
  ``DesignScore``, ``ObjectScore``, ``ScoreFunction``, ``combine_scores``, ``trial_seeds``,
  ``SCORE_KINDS``, ``Randomization``, ``ROBUST_RANDOMIZATION``.
- Batches of designs on any executor, resumable (``analysis.batch``): ``evaluate_batch``,
  ``read_batch_table``, ``map_tasks``, ``BatchError``.
- Screening with the quasi-static model, and refinement (CasADi/IPOPT) (``analysis.screening``):
  ``screen``, ``refine``, ``FeasibilityRules``, ``QuasiStaticObjective``, ``ScreeningResult``,
  ``RefinementResult``, ``RULE_NAMES``.
- Sensitivity: local elasticities, Sobol, Morris (``analysis.sensitivity``):
  ``local_sensitivity``, ``sobol_indices``, ``morris``, ``score_morris``, ``metric_names``,
  ``MetricFunction``, ``LocalSensitivity``, ``SobolResult``, ``MorrisResult``.
- Optuna studies, from one laptop to many machines (``analysis.study``): ``optimize``,
  ``open_study``, ``StudyRecord``, ``StudySummary``, ``StudyError``, ``AnalyticObjective``,
  ``paper_comparison``, ``parameter_effects``, ``rescore_study``, ``merge_rescore``,
  ``design_from_params``, ``SAMPLERS``.
- Solver convergence of scores (default against reference settings) (``analysis.convergence``):
  ``solver_convergence``, ``ConvergenceResult``.
- Friction calibration against prototype measurements (``analysis.calibrate``): ``calibrate``,
  ``read_measurements``, ``CalibrationResult``, ``Measurements``.
- Facts about one design, JSON-ready (``analysis.facts``): ``derived_quantities``,
  ``statics_report``.
- Design reports (HTML and PDF) (``analysis.report``): ``build_report``, ``ReportPaths``.

Figures live in :mod:`analysis.plotting` (bare matplotlib Figures; each result's
``.plot()`` draws through it) and the command line in :mod:`analysis.cli`.
Nothing here imports matplotlib at import time, and the names are loaded on
first use (PEP 562), so importing one module of the package does not import
the others and their heavy dependencies.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .batch import (
        BatchError,
        evaluate_batch,
        map_tasks,
        read_batch_table,
    )
    from .calibrate import (
        CalibrationResult,
        Measurements,
        calibrate,
        read_measurements,
    )
    from .convergence import (
        ConvergenceResult,
        solver_convergence,
    )
    from .facts import (
        derived_quantities,
        statics_report,
    )
    from .report import (
        ReportPaths,
        build_report,
    )
    from .scoring import (
        ROBUST_RANDOMIZATION,
        SCORE_KINDS,
        DesignScore,
        ObjectScore,
        Randomization,
        ScoreFunction,
        combine_scores,
        score_design,
        trial_seeds,
    )
    from .screening import (
        RULE_NAMES,
        FeasibilityRules,
        QuasiStaticObjective,
        RefinementResult,
        ScreeningResult,
        refine,
        screen,
    )
    from .sensitivity import (
        LocalSensitivity,
        MetricFunction,
        MorrisResult,
        SobolResult,
        local_sensitivity,
        metric_names,
        morris,
        score_morris,
        sobol_indices,
    )
    from .study import (
        SAMPLERS,
        AnalyticObjective,
        StudyError,
        StudyRecord,
        StudySummary,
        design_from_params,
        merge_rescore,
        open_study,
        optimize,
        paper_comparison,
        parameter_effects,
        rescore_study,
    )

# public name -> the submodule that defines or re-exports it
_LAZY: dict[str, str] = {
    "score_design": "scoring",
    "DesignScore": "scoring",
    "ObjectScore": "scoring",
    "ScoreFunction": "scoring",
    "combine_scores": "scoring",
    "trial_seeds": "scoring",
    "SCORE_KINDS": "scoring",
    "Randomization": "scoring",
    "ROBUST_RANDOMIZATION": "scoring",
    "evaluate_batch": "batch",
    "read_batch_table": "batch",
    "map_tasks": "batch",
    "BatchError": "batch",
    "screen": "screening",
    "refine": "screening",
    "FeasibilityRules": "screening",
    "QuasiStaticObjective": "screening",
    "ScreeningResult": "screening",
    "RefinementResult": "screening",
    "RULE_NAMES": "screening",
    "local_sensitivity": "sensitivity",
    "sobol_indices": "sensitivity",
    "morris": "sensitivity",
    "score_morris": "sensitivity",
    "metric_names": "sensitivity",
    "MetricFunction": "sensitivity",
    "LocalSensitivity": "sensitivity",
    "SobolResult": "sensitivity",
    "MorrisResult": "sensitivity",
    "optimize": "study",
    "open_study": "study",
    "StudyRecord": "study",
    "StudySummary": "study",
    "StudyError": "study",
    "AnalyticObjective": "study",
    "paper_comparison": "study",
    "parameter_effects": "study",
    "rescore_study": "study",
    "merge_rescore": "study",
    "design_from_params": "study",
    "SAMPLERS": "study",
    "solver_convergence": "convergence",
    "ConvergenceResult": "convergence",
    "calibrate": "calibrate",
    "read_measurements": "calibrate",
    "CalibrationResult": "calibrate",
    "Measurements": "calibrate",
    "derived_quantities": "facts",
    "statics_report": "facts",
    "build_report": "report",
    "ReportPaths": "report",
}

__all__ = [
    "AnalyticObjective",
    "BatchError",
    "CalibrationResult",
    "ConvergenceResult",
    "DesignScore",
    "FeasibilityRules",
    "LocalSensitivity",
    "Measurements",
    "MetricFunction",
    "MorrisResult",
    "ObjectScore",
    "QuasiStaticObjective",
    "ROBUST_RANDOMIZATION",
    "RULE_NAMES",
    "Randomization",
    "RefinementResult",
    "ReportPaths",
    "SAMPLERS",
    "SCORE_KINDS",
    "ScoreFunction",
    "ScreeningResult",
    "SobolResult",
    "StudyError",
    "StudyRecord",
    "StudySummary",
    "build_report",
    "calibrate",
    "combine_scores",
    "derived_quantities",
    "design_from_params",
    "evaluate_batch",
    "local_sensitivity",
    "map_tasks",
    "merge_rescore",
    "metric_names",
    "morris",
    "open_study",
    "optimize",
    "paper_comparison",
    "parameter_effects",
    "read_batch_table",
    "read_measurements",
    "refine",
    "rescore_study",
    "score_design",
    "score_morris",
    "screen",
    "sobol_indices",
    "solver_convergence",
    "statics_report",
    "trial_seeds",
]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
