"""Black-box refinement of designs with Optuna, from one laptop to many machines.

A *study* is an Optuna study that maximizes a design's score (by default the
paper's eq. 11 from :func:`analysis.scoring.score_design`) over the eight
parameters of the paper's Table I. The pieces are kept apart as in Optuna,
each in a private module whose public names are re-exported here:

- the search space (``_searchspace``, ``_space``): :class:`SearchSpace` (any
  design field searched, linear or log, or fixed; space files; Table I by
  default), :func:`suggest_design` (Table I, define-by-run, always feasible;
  parameters SI, ``r_I`` as the fraction ``r_I_frac``), warm-start designs
  (:func:`load_warm_start`);
- the goals (``_metrics``): the simulated score, the precision-grasp band and
  the statics metrics by name, one or several (multi-objective);
- the storage (``_storage``): :func:`resolve_storage` (SQLite file, journal
  file, any database URL), :func:`open_study`, checked storage files;
- the objective (``_objective``): the simulator or :class:`AnalyticObjective`,
  and the configuration that makes a study's scores comparable;
- the workers (``_workers``): samplers (:func:`make_sampler`), the shared
  budget, lost trials (:func:`fail_stale_trials`), worker processes;
- :func:`optimize` (``optimize``), which ties them together and runs one or
  more local worker processes; the same call (or ``crawlergrip optimize``)
  started on several machines against one database joins one study;
- the record (``record``): :class:`StudyRecord` (history, importances,
  parameter effects), :func:`paper_comparison`;
- the re-scoring of the best designs at reference settings (``rescore``):
  :func:`rescore_study`, :func:`merge_rescore`.

Units: Optuna parameters are SI (lengths m, ``k_s`` N/m, ``T_pt`` N); trial
records and summaries use the mm convention (lengths mm, ``k_s`` N/mm,
``T_pt`` N); lift heights are m and scores dimensionless.
"""

from __future__ import annotations

from ._metrics import SIMULATED_OBJECTIVES, objective_unit, parse_objectives, statics_value
from ._objective import (
    MAX_ANALYTIC_DELAY,
    OBJECT_COST_ORDER,
    OBJECT_INFO_ORDER,
    PRUNERS,
    ROBUST_BY_DEFAULT,
    STAGE_ORDERS,
    AnalyticObjective,
    AnalyticScore,
    SimulationObjective,
    make_pruner,
    protocol_hash,
    pruner_config,
    stage_order,
    trial_value,
)
from ._searchspace import (
    DEFAULT_SPACE_FILE,
    EXTENDED_SPACE_FILE,
    SearchSpace,
    SpaceParam,
    default_space,
    load_space,
    resolve_base_design,
    resolve_space,
)
from ._space import (
    PARAM_UNITS,
    STUDY_PARAMS,
    design_from_params,
    design_params,
    load_warm_start,
    suggest_design,
    widest_hand,
)
from ._storage import (
    StudyError,
    check_study_file_name,
    default_storage,
    open_study,
    resolve_storage,
)
from ._workers import SAMPLERS, budget_count, fail_stale_trials, make_sampler
from .optimize import MAX_HEARTBEAT, StudySummary, optimize
from .record import (
    EFFECT_FEATURES,
    IMPORTANCE_METHODS,
    StudyRecord,
    paper_comparison,
    parameter_effects,
    plot_history,
)
from .rescore import (
    RescoredDesign,
    RescoreResult,
    RescoreSettings,
    merge_rescore,
    rescore_settings,
    rescore_study,
)

__all__ = [
    "DEFAULT_SPACE_FILE",
    "EXTENDED_SPACE_FILE",
    "OBJECT_COST_ORDER",
    "OBJECT_INFO_ORDER",
    "PRUNERS",
    "STAGE_ORDERS",
    "SIMULATED_OBJECTIVES",
    "SearchSpace",
    "SpaceParam",
    "default_space",
    "load_space",
    "make_pruner",
    "objective_unit",
    "parse_objectives",
    "pruner_config",
    "resolve_base_design",
    "resolve_space",
    "stage_order",
    "statics_value",
    "trial_value",
    "EFFECT_FEATURES",
    "IMPORTANCE_METHODS",
    "MAX_ANALYTIC_DELAY",
    "MAX_HEARTBEAT",
    "PARAM_UNITS",
    "ROBUST_BY_DEFAULT",
    "SAMPLERS",
    "STUDY_PARAMS",
    "AnalyticObjective",
    "AnalyticScore",
    "RescoreResult",
    "RescoreSettings",
    "RescoredDesign",
    "SimulationObjective",
    "StudyError",
    "StudyRecord",
    "StudySummary",
    "budget_count",
    "check_study_file_name",
    "default_storage",
    "design_from_params",
    "design_params",
    "fail_stale_trials",
    "load_warm_start",
    "make_sampler",
    "merge_rescore",
    "open_study",
    "optimize",
    "paper_comparison",
    "parameter_effects",
    "plot_history",
    "protocol_hash",
    "rescore_settings",
    "rescore_study",
    "resolve_storage",
    "suggest_design",
    "widest_hand",
]
