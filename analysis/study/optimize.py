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

import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from tendon_model.design import GripperDesign
from tendon_model.errors import ArgumentError, UnknownKeyError

from .._util import check_float, check_int, check_workers, json_safe
from ._join import (
    MAX_HEARTBEAT,
    _check_before_storage,
    _check_goals,
    _check_join,
    _check_space_join,
    _engine_reference_scores,
    _engines_config,
    _existing_config,
    _n_objects,
    _new_config,
    _on_base,
    _paper_on,
    _space_config,
    _study_settings,
)
from ._metrics import needs_simulation, parse_objectives
from ._objective import CONFIG_ATTR, default_rules, objective_kind, resolve_objective, resolve_randomize
from ._protocol import protocol_config, protocol_hash
from ._searchspace import SearchSpace, default_space, resolve_base_design, resolve_space
from ._space import constants_mm
from ._stages import pruner_config, stage_order
from ._storage import StudyError, names_storage, resolve_storage, study_setup_lock
from ._summary import StudySummary, _summary
from ._trial import TrialObjective
from ._workers import SAMPLERS, WorkerJob, budget_count, fail_stale_trials, make_sampler, run_workers

__all__ = ["optimize", "StudySummary", "MAX_HEARTBEAT"]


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
    space: Any = None,
    protocol: Any = None,
    randomize: Any = None,
    progress: bool | None = False,
    base_design: Any = None,
    objectives: Any = None,
    pruner: Any = None,
    jit: bool | None = None,
    engines: Sequence[Any] | None = None,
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
    space : SearchSpace, str, Path, mapping or DesignSpace, optional
        What the study searches (:class:`~analysis.study.SearchSpace`: any design field
        with bounds and a linear or log scale, or fixed; a space file, see
        docs/study.md). ``None``: the space a joined study recorded, else Table I's
        eight parameters (``analysis/study/spaces/table1.toml``). Recorded in the
        study (``search_space``); joining a study that recorded another space raises
        :class:`StudyError` naming the difference.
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
    base_design : GripperDesign, "paper" or path, optional
        The design every field the space does not set comes from (the designer's motor
        ``T_max``, stroke, tip, ...), with ``constants`` laid over it. ``None``: the one a
        joined study recorded, else the paper's Table I optimum. Recorded
        (``base_design_mm``); joining with another base (in a field the space does not
        search) raises :class:`StudyError` naming the field.
    objectives : str or sequence of str, optional
        The goals, all maximized (:mod:`analysis.study._metrics`: ``score``, ``mean``,
        ``minimum``, ``precision_band``, ``precision_band@W``, statics metrics); two or more
        make a multi-objective study (Pareto front; sampler ``tpe`` or ``nsga2``).
        ``None``: the joined study's, else ``("score",)``.
    pruner : {"none", "sha", "hyperband"} or dict, optional
        Multi-fidelity: score each design in stages (trial 0 of each object, cheapest
        first, :data:`~analysis.study.OBJECT_COST_ORDER`; then the other
        trials), report the partial eq. 11 after each object and prune with Optuna's
        successive-halving or Hyperband pruner (:func:`~analysis.study.pruner_config`).
        Complete trials have the same scores as without. Single simulated goal only.
        ``None``: the joined study's, else none. Recorded (``pruner``).
    jit : bool, optional
        Start the compiled trial loop (:func:`planar_sim.jit.enable`) in every worker; the
        results are the same bit for bit. ``None``: on when numba can run here and the
        study simulates.
    engines : sequence of str or EngineSettings, optional
        The physics engines of the simulation objective (default Pymunk alone). One engine: the
        study scores in it. Two or more (``["pymunk", "mujoco"]``): every design is scored in
        each, and its value is the smallest over the engines of its score over the paper
        design's score in that engine (:class:`analysis.engines.EnsembleScore`); the paper
        design's scores are computed once when the study is created and recorded with it. A
        study is joined only with the engines it was created with.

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
    if space is not None:
        space = resolve_space(space)
    if base_design is not None:
        base_design = resolve_base_design(base_design)
    objectives = None if objectives is None else parse_objectives(objectives)
    if pruner is not None:  # name and numbers checked early
        pruner_config(pruner, _n_objects(objects))
    randomize = resolve_randomize(randomize, kind)
    randomization_cfg = None if randomize is None else json_safe(randomize.to_dict())
    constants = dict(constants or {})
    GripperDesign.paper_optimum(**constants)  # constants that make no design are refused here
    # Everything is checked before the storage is opened: a bad run leaves no study behind;
    # a space, base or goals left to the study are checked again once it is read.
    pre_space = space if space is not None else default_space()
    pre_base = resolve_base_design(base_design, constants)
    pre_space.check(pre_base)
    _check_goals(objectives or ("score",), pruner, sampler, kind)
    engines_cfg = _engines_config(engines, kind)
    warm_start = _check_before_storage(
        objects,
        kind,
        warm_start,
        warm_start_k,
        heartbeat_interval,
        grace_period,
        stale_after,
        pre_base,
        pre_space,
    )
    # One run at a time opens the storage (a new file's schema), creates or loads the study and
    # checks or records its settings, so two runs started together cannot both record theirs.
    with study_setup_lock(storage, study_name):
        st = resolve_storage(
            storage, study_name, heartbeat_interval=heartbeat_interval, grace_period=grace_period
        )
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        old = _existing_config(study_name, st)
        space, base_design, objectives, pruner = _study_settings(
            study_name, old, space, base_design, constants, objectives, pruner, objects
        )
        _check_goals(objectives, pruner, sampler, kind)
        old_goals = tuple((old or {}).get("objectives") or ("score",))
        if old is not None and old_goals != objectives:
            raise StudyError(
                f"study {study_name!r} was created with objectives {','.join(old_goals)}; this run asks "
                f"{','.join(objectives)}"
            )
        if len(objectives) == 1:
            study = optuna.create_study(
                study_name=study_name, storage=st, direction="maximize", load_if_exists=True
            )
        else:
            study = optuna.create_study(
                study_name=study_name,
                storage=st,
                directions=["maximize"] * len(objectives),
                load_if_exists=True,
            )
        if len(study.directions) != len(objectives):
            raise StudyError(
                f"study {study_name!r} has {len(study.directions)} goal(s); this run asks {len(objectives)} "
                f"({', '.join(objectives)})"
            )

        protocol_cfg = protocol_config(kind, protocol)
        config = {
            "objective": None,  # set below, with the scoring seed the study keeps
            "objects": list(objects) if objects is not None else None,
            "trials_per_object": trials_per_object,
            "eval_seed": eval_seed,
            "constants_mm": json_safe(constants_mm(constants)),
            "engines": engines_cfg,
        }
        old = study.user_attrs.get(CONFIG_ATTR)
        study_cfg = _space_config(space, base_design, objectives, pruner)
        if old is not None and old.get("eval_seed") != eval_seed:
            eval_seed = config["eval_seed"] = int(old["eval_seed"])
        eng = tuple(e["engine"] if e["engine"] == "pymunk" else e for e in config["engines"] or ())
        refs: tuple = ()
        if len(eng) >= 2:
            refs = tuple((old or {}).get("engine_reference_scores") or ())
            if len(refs) != len(eng):
                refs = _engine_reference_scores(
                    eng, objects, trials_per_object, eval_seed, protocol, randomize, base_design, space
                )
            config["engine_reference_scores"] = list(refs)
        evaluate, config["objective"] = resolve_objective(
            objective,
            objects,
            trials_per_object,
            eval_seed,
            protocol,
            randomize,
            engines=eng,
            reference_scores=refs,
        )
        if old is None:
            new = _new_config(
                config, sampler, seed, space, protocol_cfg, randomization_cfg, study_cfg, base_design
            )
            study.set_user_attr(CONFIG_ATTR, new)
        else:
            _check_join(study_name, old, config, protocol_cfg, randomization_cfg)
            _check_space_join(study_name, old, space, base_design, objectives, pruner)

    stale = fail_stale_trials(study, stale_after)
    n_enq = 0
    if enqueue_paper:
        n_enq += _enqueue(study, [_paper_on(base_design, space)], "paper", space)
    if warm_start is not None:
        n_enq += _enqueue(study, [_on_base(d, base_design, space) for d in warm_start], "warm_start", space)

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
        protocol_info=protocol_info,
        search=space,
        base=base_design,
        objectives=objectives,
        pruner=pruner,
        order=None if pruner is None else tuple(stage_order(objects, pruner.get("order", "cost"))),
    )
    if jit is None:
        jit = kind == "simulation" and needs_simulation(objectives) and _jit_available()
    jobs = [
        WorkerJob(
            study_name,
            storage,
            sampler,
            seed,
            i,
            obj,
            timeout,
            heartbeat_interval,
            grace_period,
            jit=bool(jit),
        )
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


def _enqueue(study: Any, designs: Sequence[GripperDesign], origin: str, space: SearchSpace) -> int:
    """Enqueue designs (skipping any already enqueued) with the attribute ``origin``; returns how many."""
    for d in designs:
        study.enqueue_trial(space.params_of(d), user_attrs={"origin": origin}, skip_if_exists=True)
    return len(designs)


def _jit_available() -> bool:
    """Whether the compiled trial loop can run here (numba importable, a supported machine)."""
    try:
        from planar_sim import jit
    except ImportError:
        return False
    return jit.available() == ""
