"""What users do with the model and the simulator: scores, batches, screening,
sensitivity, studies, reports and the command line.

Nothing here imports matplotlib at import time; plotting happens inside the
result objects' ``plot`` methods.
"""

from __future__ import annotations

from .batch import BatchError, default_workers, evaluate_batch, map_tasks, read_batch_table, row_key, versions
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
    StudySummary,
    fail_stale_trials,
    open_study,
    optimize,
    resolve_storage,
    suggest_design,
)
from .study_record import StudyRecord, paper_comparison, parameter_effects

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
