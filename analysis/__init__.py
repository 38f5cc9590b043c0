"""What users do with the model and the simulator: scores, batches, screening,
sensitivity, studies, reports and the command line.

Nothing here imports matplotlib at import time; plotting happens inside the
result objects' ``plot`` methods.

The public names are loaded on first use (PEP 562), so importing one module of
the package (say, the simulator's fast path) does not import the others and
their heavy dependencies.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ._util import versions
    from .batch import (
        BatchError,
        default_workers,
        evaluate_batch,
        map_tasks,
        read_batch_table,
        row_key,
    )
    from .report import ReportPaths, build_report
    from .scoring import (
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
        fail_stale_trials,
        open_study,
        optimize,
        paper_comparison,
        parameter_effects,
        resolve_storage,
        suggest_design,
    )

__all__ = [
    "ReportPaths",
    "build_report",
    "SAMPLERS",
    "AnalyticObjective",
    "StudyError",
    "StudyRecord",
    "StudySummary",
    "fail_stale_trials",
    "open_study",
    "optimize",
    "paper_comparison",
    "parameter_effects",
    "resolve_storage",
    "suggest_design",
    "RULE_NAMES",
    "SCORE_KINDS",
    "BatchError",
    "DesignScore",
    "FeasibilityRules",
    "LocalSensitivity",
    "MorrisResult",
    "ObjectScore",
    "QuasiStaticObjective",
    "Randomization",
    "RefinementResult",
    "ScoreFunction",
    "ScreeningResult",
    "SobolResult",
    "combine_scores",
    "default_workers",
    "evaluate_batch",
    "local_sensitivity",
    "map_tasks",
    "metric_names",
    "morris",
    "read_batch_table",
    "refine",
    "row_key",
    "score_design",
    "score_morris",
    "screen",
    "sobol_indices",
    "trial_seeds",
    "versions",
]

# public name -> the submodule that defines it
_LAZY: dict[str, str] = {
    "AnalyticObjective": "study",
    "BatchError": "batch",
    "DesignScore": "scoring",
    "FeasibilityRules": "screening",
    "LocalSensitivity": "sensitivity",
    "MorrisResult": "sensitivity",
    "ObjectScore": "scoring",
    "QuasiStaticObjective": "screening",
    "RULE_NAMES": "screening",
    "Randomization": "scoring",  # planar_sim.randomize, re-exported
    "RefinementResult": "screening",
    "ReportPaths": "report",
    "SAMPLERS": "study",
    "SCORE_KINDS": "scoring",
    "ScoreFunction": "scoring",
    "ScreeningResult": "screening",
    "SobolResult": "sensitivity",
    "StudyError": "study",
    "StudyRecord": "study",
    "StudySummary": "study",
    "build_report": "report",
    "combine_scores": "scoring",
    "default_workers": "batch",
    "evaluate_batch": "batch",
    "fail_stale_trials": "study",
    "local_sensitivity": "sensitivity",
    "map_tasks": "batch",
    "metric_names": "sensitivity",
    "morris": "sensitivity",
    "open_study": "study",
    "optimize": "study",
    "paper_comparison": "study",
    "parameter_effects": "study",
    "read_batch_table": "batch",
    "refine": "screening",
    "resolve_storage": "study",
    "row_key": "batch",
    "score_design": "scoring",
    "score_morris": "sensitivity",
    "screen": "screening",
    "sobol_indices": "sensitivity",
    "suggest_design": "study",
    "trial_seeds": "scoring",
    "versions": "_util",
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
