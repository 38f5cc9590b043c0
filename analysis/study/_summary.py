"""What :func:`analysis.study.optimize` returns: :class:`StudySummary`, its best designs and counts."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from .._util import json_safe, redact_url
from ._objective import CONFIG_ATTR
from ._storage import default_storage
from .record import StudyRecord


@dataclass
class StudySummary:
    """What :func:`optimize` did and where the study stands.

    Attributes
    ----------
    study_name : str
        Study name.
    storage : str
        Storage (password redacted).
    n_trials : int
        The budget asked for (total budgeted trials in the study).
    n_complete, n_pruned, n_failed, n_running : int
        Trials in the study by state after the run (``n_failed`` without
        surplus trials).
    n_enqueued : int
        Designs enqueued by this call (warm start, paper).
    n_stale_failed : int
        Lost RUNNING trials failed on start.
    best_value : float or None
        Best score (dimensionless) or None.
    best_trial : int or None
        Number of the best trial.
    best_params_mm : dict
        The best design's 8 parameters in the mm convention.
    wall_time_s : float
        Wall time of the call, s.
    study : optuna.Study
        The study itself (for in-memory studies the only way to reach it).
    workers : int
        Local worker processes.
    sampler : str
        Sampler name.
    seed : int
        Sampler seed.
    """

    study_name: str
    storage: str
    n_trials: int
    n_complete: int
    n_pruned: int
    n_failed: int
    n_running: int
    n_enqueued: int
    n_stale_failed: int
    best_value: float | None
    best_trial: int | None
    best_params_mm: dict[str, float]
    wall_time_s: float
    workers: int
    sampler: str
    seed: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict."""
        d = {
            f.name: getattr(self, f.name)
            for f in dataclasses.fields(self)
            if f.name not in ("_storage_spec", "study")
        }
        return json_safe(d)

    def record(self, **kwargs: Any) -> Any:
        """The study's :class:`~analysis.study.StudyRecord` (kwargs go to ``StudyRecord.load``)."""
        return StudyRecord.load(self.study_name, self._storage_spec, **kwargs)

    _storage_spec: str | None = field(default=None, repr=False)
    study: Any = field(default=None, repr=False, compare=False)


def _summary(
    study: Any,
    storage: str | None,
    n_trials: int,
    n_enq: int,
    n_stale: int,
    wall: float,
    workers: int,
    sampler: str,
    seed: int,
) -> StudySummary:
    from optuna.trial import TrialState

    trials = study.get_trials(deepcopy=False)
    count = lambda s: sum(t.state == s for t in trials)  # noqa: E731
    n_failed = sum(t.state == TrialState.FAIL and not t.user_attrs.get("surplus") for t in trials)
    from ._trial import trial_value

    config = study.user_attrs.get(CONFIG_ATTR) or {}
    complete = [t for t in trials if t.state == TrialState.COMPLETE and trial_value(t, config) is not None]
    best = max(complete, key=lambda t: trial_value(t, config)) if complete else None
    spec = storage if storage is not None else default_storage(study.study_name)
    return StudySummary(
        study_name=study.study_name,
        storage=redact_url(spec),
        n_trials=n_trials,
        n_complete=count(TrialState.COMPLETE),
        n_pruned=count(TrialState.PRUNED),
        n_failed=n_failed,
        n_running=count(TrialState.RUNNING),
        n_enqueued=n_enq,
        n_stale_failed=n_stale,
        best_value=None if best is None else float(trial_value(best, config)),
        best_trial=None if best is None else best.number,
        best_params_mm=dict(best.user_attrs.get("design_mm", {})) if best else {},
        wall_time_s=wall,
        workers=workers,
        sampler=sampler,
        seed=seed,
        _storage_spec=spec,
        study=study,
    )
