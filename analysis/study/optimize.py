"""One call that creates or joins a study and runs its trials: :func:`optimize`, and its summary.

Trial budget
------------
``n_trials`` is the total of *budgeted* trials in the study, whoever runs
them: complete, pruned, running, and failed-with-an-error trials. A trial
lost with its worker (killed, machine down) is not budgeted, so a resumed
study ends with ``n_trials`` finished trials. A worker stops when the budget
is reached; a trial that starts although the budget is already taken (a race
between workers) is closed at once as FAIL with the user attribute
``surplus`` and never evaluated, so the budget is never exceeded.

Lost trials
-----------
A worker killed mid-trial leaves its trial RUNNING. With RDB storages
(SQLite, PostgreSQL, ...) Optuna's heartbeat (``heartbeat_interval``,
``grace_period``) marks it FAIL as soon as another worker starts a trial.
The journal storage has no heartbeat: every trial records its worker's host
and pid, and :func:`~analysis.study.fail_stale_trials` (run by
:func:`optimize` on start) fails RUNNING trials whose worker process on this
host is gone. RUNNING trials of other hosts on a journal file are failed only
when older than ``stale_after`` seconds, if given.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

from tendon_model.design import DESIGN_SPACE, DesignSpace, GripperDesign
from tendon_model.errors import ArgumentError, UnknownKeyError

from .._util import check_float, check_int, check_workers, json_safe, redact_url, versions
from ._objective import (
    CONFIG_ATTR,
    TrialObjective,
    check_protocol,
    check_randomization,
    default_rules,
    objective_kind,
    protocol_config,
    protocol_hash,
    resolve_objective,
    resolve_randomize,
)
from ._space import PARAM_UNITS, constants_mm, design_params, enqueue, load_warm_start, widest_hand
from ._storage import StudyError, default_storage, names_storage, resolve_storage, study_setup_lock
from ._workers import SAMPLERS, WorkerJob, budget_count, fail_stale_trials, make_sampler, run_workers
from .record import StudyRecord

__all__ = ["optimize", "StudySummary", "MAX_HEARTBEAT"]

#: Config keys that must match for a run to join a study (``eval_seed``: the study's is kept).
_COMPARED_CONFIG = ("objective", "objects", "trials_per_object", "constants_mm")
#: Longest heartbeat interval, s: a dead worker's trial is failed after 4 intervals at most.
MAX_HEARTBEAT: int = 3600


@names_storage
def optimize(
    study_name: str,
    storage: str | None = None,
    n_trials: int = 100,
    workers: int = 1,
    sampler: str = "tpe",
    seed: int = 0,
    objects: Sequence[str] | None = None,
    trials_per_object: int = 4,
    warm_start: Any = None,
    warm_start_k: int = 10,
    enqueue_paper: bool = False,
    prune_infeasible: bool = True,
    timeout: float | None = None,
    *,
    objective: Any = None,
    rules: Callable[[GripperDesign], list[str]] | None = None,
    constants: Mapping[str, Any] | None = None,
    eval_seed: int | None = None,
    heartbeat_interval: int | None = 30,
    grace_period: int | None = None,
    stale_after: float | None = None,
    space: DesignSpace = DESIGN_SPACE,
    protocol: Any = None,
    randomize: Any = None,
    progress: bool | None = False,
) -> StudySummary:
    """Create or join a study and run trials until it holds ``n_trials`` budgeted trials.

    Parameters
    ----------
    study_name : str
        Study name; an existing study of that name in ``storage`` is joined.
    storage : str, optional
        ``None`` (``sqlite:///<study_name>.db``), ``journal:PATH``, a database
        URL or ``:memory:``; see :func:`analysis.study.resolve_storage`.
    n_trials : int
        Total budgeted trials in the study (>= 1), across all workers and
        machines (see the module notes).
    workers : int
        Local worker processes (>= 1); 1 runs in this process.
    sampler : {"tpe", "cmaes", "random"}
        Sampler (see :func:`analysis.study.make_sampler`).
    seed : int
        Sampler seed (>= 0); each worker derives its own from it. Also the
        scoring seed of a new study unless ``eval_seed`` is given.
    objects : sequence of str, optional
        Object specs; default the paper's seven.
    trials_per_object : int
        Simulated trials per object (the paper's m = 4).
    warm_start : ScreeningResult, list of GripperDesign or path, optional
        Designs enqueued before sampling (see :func:`analysis.study.load_warm_start`).
    warm_start_k : int
        How many of a screening result's best designs to enqueue.
    enqueue_paper : bool
        Also enqueue the paper's optimum (Table I).
    prune_infeasible : bool
        Skip designs that fail the quasi-static rules
        (:class:`analysis.screening.FeasibilityRules`), recorded as PRUNED with
        the failed rules in ``failed_rules``.
    timeout : float, optional
        Stop starting trials after this many seconds (per worker).
    objective : callable or {"simulation", "analytic"}, optional
        ``design -> DesignScore``-like (``score``, ``valid``, ``objects``,
        ``to_dict()``); default the simulator via ``score_design``. Must be
        picklable when ``workers > 1``.
    rules : callable, optional
        ``design -> list of failed rule names``; default ``FeasibilityRules().check``.
    constants : mapping, optional
        Non-optimized design fields (SI) used for every design.
    eval_seed : int, optional
        Scoring seed (common to all designs); default ``seed``. A study that is
        joined keeps the one it was created with.
    heartbeat_interval, grace_period : int, optional
        Heartbeat of RDB storages, s (see :func:`analysis.study.resolve_storage`).
    stale_after : float, optional
        Fail RUNNING trials older than this on start, s (see :func:`analysis.study.fail_stale_trials`).
    space : DesignSpace
        Search box; default Table I.
    protocol : planar_sim.protocol.TrialProtocol, optional
        How the simulation objective runs a trial (default ``TrialProtocol()``).
        Recorded in the study's configuration; joining a study that recorded
        another protocol raises :class:`StudyError` naming the differing
        fields (a study that recorded none is joined; see the module notes).
    randomize : bool, "robust" or analysis.scoring.Randomization, optional
        The robust objective: each trial of the simulation objective is
        scored under this domain randomization, drawn from the trial's seeds
        (``True`` or ``"robust"``: :data:`analysis.scoring.ROBUST_RANDOMIZATION`;
        ``False``: none; ``None``: :data:`analysis.study.ROBUST_BY_DEFAULT`). Recorded in the
        study's configuration (``randomization``); joining a study recorded
        with another setting raises :class:`StudyError`.
    progress : bool or None
        A bar on stderr of the study's budgeted trials (whoever runs them), updated after
        every local trial and polled once a second while workers run: True always, False
        never, None only when stderr is a terminal (:mod:`analysis.progress`).

    Returns
    -------
    StudySummary
    """
    import optuna

    t0 = time.perf_counter()
    if not isinstance(study_name, str) or not study_name.strip():
        raise ArgumentError("study_name", study_name, "must be a non-empty string")
    n_trials = check_int("n_trials", n_trials, 1)
    workers = check_workers(workers)  # at most 4 per core, with or without --oversubscribe
    seed = check_int("seed", seed, 0)
    trials_per_object = check_int("trials_per_object", trials_per_object, 1)
    if sampler not in SAMPLERS:
        raise UnknownKeyError("sampler", sampler, SAMPLERS)
    timeout = check_float("timeout", timeout, 0, lo_open=True, allow_none=True, what="s")
    if workers > 1 and storage in (":memory:", "memory"):
        raise StudyError("workers > 1 need a storage that processes share (sqlite, journal or a database)")
    make_sampler(sampler, seed)  # fails early when the sampler cannot be built
    eval_seed = seed if eval_seed is None else check_int("eval_seed", eval_seed, 0)
    kind = objective_kind(objective)
    randomize = resolve_randomize(randomize, kind)
    randomization_cfg = None if randomize is None else json_safe(randomize.to_dict())
    constants = dict(constants or {})
    # Everything is checked before the storage is opened: a bad run leaves no study behind.
    warm_start = _check_before_storage(
        objects,
        kind,
        warm_start,
        warm_start_k,
        heartbeat_interval,
        grace_period,
        stale_after,
        constants,
        space,
    )
    # One run at a time opens the storage (a new file's schema), creates or loads the study and
    # checks or records its settings, so two runs started together cannot both record theirs.
    with study_setup_lock(storage, study_name):
        st = resolve_storage(
            storage, study_name, heartbeat_interval=heartbeat_interval, grace_period=grace_period
        )
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        study = optuna.create_study(
            study_name=study_name, storage=st, direction="maximize", load_if_exists=True
        )

        protocol_cfg = protocol_config(kind, protocol)
        config = {
            "objective": None,  # set below, with the scoring seed the study keeps
            "objects": list(objects) if objects is not None else None,
            "trials_per_object": trials_per_object,
            "eval_seed": eval_seed,
            "constants_mm": json_safe(constants_mm(constants)),
        }
        old = study.user_attrs.get(CONFIG_ATTR)
        if old is not None and old.get("eval_seed") != eval_seed:
            eval_seed = config["eval_seed"] = int(old["eval_seed"])
        evaluate, config["objective"] = resolve_objective(
            objective, objects, trials_per_object, eval_seed, protocol, randomize
        )
        if old is None:
            new = _new_config(config, sampler, seed, space, protocol_cfg, randomization_cfg)
            study.set_user_attr(CONFIG_ATTR, new)
        else:
            _check_join(study_name, old, config, protocol_cfg, randomization_cfg)

    stale = fail_stale_trials(study, stale_after)
    n_enq = 0
    if enqueue_paper:
        n_enq += enqueue(study, [GripperDesign.paper_optimum(**constants)], "paper", space)
    if warm_start is not None:
        n_enq += enqueue(study, warm_start, "warm_start", space)

    if rules is None and prune_infeasible:
        rules = default_rules()
    protocol_info = (
        None if protocol_cfg is None else {"dt": protocol_cfg.get("dt"), "hash": protocol_hash(protocol_cfg)}
    )
    obj = TrialObjective(
        evaluate=evaluate,
        rules=rules if prune_infeasible else None,
        n_trials=n_trials,
        constants=constants,
        space=space,
        protocol_info=protocol_info,
    )
    jobs = [
        WorkerJob(study_name, storage, sampler, seed, i, obj, timeout, heartbeat_interval, grace_period)
        for i in range(workers)
    ]
    from ..progress import progress_bar

    bar = progress_bar(
        n_trials, "trials", progress, initial=min(budget_count(study.get_trials(deepcopy=False)), n_trials)
    )

    def poll() -> None:
        if bar.disable:
            return
        n = min(budget_count(study.get_trials(deepcopy=False)), n_trials)
        if n != bar.n:
            bar.update(n - bar.n)
            if n == n_trials:
                bar.refresh()  # the last count is drawn even when it came within tqdm's redraw interval

    try:
        run_workers(jobs, st, study, poll)
    finally:
        bar.close()
    return _summary(
        study, storage, n_trials, n_enq, len(stale), time.perf_counter() - t0, workers, sampler, seed
    )


def _new_config(
    config: dict[str, Any],
    sampler: str,
    seed: int,
    space: DesignSpace,
    protocol_cfg: dict[str, Any] | None,
    randomization_cfg: dict[str, Any] | None,
) -> dict[str, Any]:
    """The configuration a new study records (user attribute :data:`CONFIG_ATTR`), JSON-safe."""
    return json_safe(
        {
            **config,
            "sampler": sampler,
            "seed": seed,
            "param_units": PARAM_UNITS,
            "space": {
                "names": list(space.names),
                "lower": space.lower.tolist(),
                "upper": space.upper.tolist(),
                "delta": space.delta,
            },
            "created": datetime.now(UTC).isoformat(timespec="seconds"),
            "versions": versions("optuna", "SQLAlchemy"),
            "protocol": protocol_cfg,
            "randomization": randomization_cfg,
        }
    )


def _check_join(
    study_name: str,
    old: Mapping[str, Any],
    config: Mapping[str, Any],
    protocol_cfg: dict[str, Any] | None,
    randomization_cfg: dict[str, Any] | None,
) -> None:
    """Refuse (:class:`StudyError`) a run whose scores would not be comparable with the study's."""
    for k in _COMPARED_CONFIG:
        if json_safe(config[k]) != old.get(k):
            raise StudyError(
                f"study {study_name!r} was created with {k}={old.get(k)!r}; this run asks "
                f"{k}={json_safe(config[k])!r} (scores would not be comparable)"
            )
    check_protocol(study_name, old, protocol_cfg)
    check_randomization(study_name, old, randomization_cfg)


def _check_before_storage(
    objects: Sequence[Any] | None,
    kind: str,
    warm_start: Any,
    warm_start_k: int,
    heartbeat_interval: Any,
    grace_period: Any,
    stale_after: Any,
    constants: Mapping[str, Any],
    space: DesignSpace,
) -> list[GripperDesign] | None:
    """Check the arguments of :func:`optimize` that the storage does not need; returns the warm-start designs.

    The constants must make a design, objects must parse (and, for the
    simulation objective, fit the widest open hand of the search box), the
    warm start must load and lie inside the box, and the heartbeat, grace
    period and stale age must be in range.
    """
    GripperDesign.paper_optimum(**constants)  # constants that make no design are refused here
    if objects is not None:
        from planar_sim.objects import check_fits, parse_object

        if isinstance(objects, str) or not isinstance(objects, Sequence) or not objects:
            raise ArgumentError("objects", objects, "must be a non-empty list of object specs")
        hand = widest_hand(space, constants) if kind == "simulation" else None
        for o in objects:
            if hand is None:
                parse_object(o)
            else:
                check_fits(hand, o, "the open hand of any design in the search box")
    check_int("heartbeat_interval", heartbeat_interval, 1, MAX_HEARTBEAT, allow_none=True, what="s")
    check_int("grace_period", grace_period, 1, 4 * MAX_HEARTBEAT, allow_none=True, what="s")
    check_float("stale_after", stale_after, 0, lo_open=True, allow_none=True, what="s")
    check_int("warm_start_k", warm_start_k, 0)
    if warm_start is None:
        return None
    designs = load_warm_start(warm_start, warm_start_k)
    designs = [d.replace(**constants) if constants else d for d in designs]
    for d in designs:
        design_params(d, space)  # inside the search box, or one line naming the bound
    return designs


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
    complete = [t for t in trials if t.state == TrialState.COMPLETE and t.value is not None]
    best = max(complete, key=lambda t: t.value) if complete else None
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
        best_value=None if best is None else float(best.value),
        best_trial=None if best is None else best.number,
        best_params_mm=dict(best.user_attrs.get("design_mm", {})) if best else {},
        wall_time_s=wall,
        workers=workers,
        sampler=sampler,
        seed=seed,
        _storage_spec=spec,
        study=study,
    )
