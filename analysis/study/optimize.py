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

from tendon_model.design import OPTIMIZED, GripperDesign
from tendon_model.errors import ArgumentError, UnknownKeyError

from .._util import check_float, check_int, check_workers, json_safe, redact_url, versions
from ._metrics import needs_simulation, parse_objectives
from ._objective import CONFIG_ATTR, default_rules, objective_kind, resolve_objective, resolve_randomize
from ._protocol import check_protocol, check_randomization, protocol_config, protocol_hash
from ._searchspace import SearchSpace, default_space, resolve_base_design, resolve_space
from ._space import constants_mm, load_warm_start
from ._stages import pruner_config, stage_order
from ._storage import StudyError, default_storage, names_storage, resolve_storage, study_setup_lock
from ._trial import TrialObjective
from ._workers import SAMPLERS, WorkerJob, budget_count, fail_stale_trials, make_sampler, run_workers
from .record import StudyRecord

__all__ = ["optimize", "StudySummary", "MAX_HEARTBEAT"]

#: Config keys that must match for a run to join a study (``eval_seed``: the study's is kept).
_COMPARED_CONFIG = ("objective", "objects", "trials_per_object", "constants_mm", "engines")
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


def _new_config(
    config: dict[str, Any],
    sampler: str,
    seed: int,
    space: SearchSpace,
    protocol_cfg: dict[str, Any] | None,
    randomization_cfg: dict[str, Any] | None,
    study_cfg: dict[str, Any],
    base: GripperDesign,
) -> dict[str, Any]:
    """The configuration a new study records (user attribute :data:`CONFIG_ATTR`), JSON-safe."""
    searched = [space.param(n) for n in space.searched]
    return json_safe(
        {
            **config,
            "sampler": sampler,
            "seed": seed,
            "param_units": space.param_units(),
            "space": {
                "names": [p.name for p in searched],
                "lower": [p.low for p in searched],
                "upper": [p.high for p in searched],
                "delta": base.delta,
            },
            **study_cfg,
            "created": datetime.now(UTC).isoformat(timespec="seconds"),
            "versions": versions("optuna", "SQLAlchemy"),
            "protocol": protocol_cfg,
            "randomization": randomization_cfg,
        }
    )


def _engines_config(engines: Sequence[Any] | None, kind: str) -> list[dict[str, Any]] | None:
    """The engines a study records: None for Pymunk alone (as every study before there were two)."""
    if engines is None:
        return None
    from planar_sim.engine import engine_list

    got = engine_list(engines)
    if not got:
        raise ArgumentError("engines", engines, "must name at least one engine")
    names = [g.name for g in got]
    if kind != "simulation":
        raise ArgumentError("engines", ",".join(names), "goes with the simulation objective")
    if names == ["pymunk"]:
        return None
    return [g.check_available().to_dict() for g in got]


def _engine_reference_scores(
    engines: tuple, objects: Any, trials: int, seed: int, protocol: Any, randomize: Any, base: Any, space: Any
) -> tuple[float, ...]:
    """The paper design's score (on the study's base) in each engine, at the study's settings and seeds."""
    from ._simulation import SimulationObjective

    paper = _paper_on(base, space)
    objs = tuple(objects) if objects is not None else None
    out = []
    for e in engines:
        s = SimulationObjective(objs, trials, seed, protocol, randomize, engine=e)(paper)
        name = e if isinstance(e, str) else e.get("engine")
        if not s.valid or not s.score > 0:
            raise StudyError(
                f"the paper design has no valid score in engine {name!r} to normalise the study by"
            )
        out.append(float(s.score))
    return tuple(out)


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
    base: GripperDesign,
    space: SearchSpace,
) -> list[GripperDesign] | None:
    """Check the arguments of :func:`optimize` that the storage does not need; returns the warm-start designs.

    The constants must make a design, objects must parse (and, for the
    simulation objective, fit the widest open hand of the search box), the
    warm start must load and lie inside the box, and the heartbeat, grace
    period and stale age must be in range.
    """
    if objects is not None:
        from planar_sim.objects import check_fits, parse_object

        if isinstance(objects, str) or not isinstance(objects, Sequence) or not objects:
            raise ArgumentError("objects", objects, "must be a non-empty list of object specs")
        hand = _widest(space, base) if kind == "simulation" else None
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
    for d in designs:
        space.params_of(_on_base(d, base, space))  # inside the search space, or one line naming the bound
    return designs


def _widest(space: SearchSpace, base: GripperDesign) -> GripperDesign:
    """The design of the space whose open hand is widest (largest ``l_M`` and ``l_P``), SI."""
    v = {**base.to_dict(), **space.fixed_values}
    for n in ("l_P", "l_M"):
        if n in space.searched:
            v[n] = space.param(n).high
    return GripperDesign.from_dict(v)


def _on_base(design: GripperDesign, base: GripperDesign, space: SearchSpace) -> GripperDesign:
    """A warm-start design on the study's base: its searched fields, the base's and the space's others."""
    v = {**base.to_dict(), **space.fixed_values}
    v.update({n: getattr(design, n) for n in space.searched})
    return GripperDesign.from_dict(v)


def _paper_on(base: GripperDesign, space: SearchSpace) -> GripperDesign:
    """Table I's optimum on the study's base (its eight parameters, the base's and the space's others)."""
    paper = GripperDesign.paper_optimum()
    v = {**base.to_dict(), **{n: getattr(paper, n) for n in OPTIMIZED}, **space.fixed_values}
    return GripperDesign.from_dict(v)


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


def _check_goals(objectives: Sequence[str], pruner: Any, sampler: str, kind: str) -> None:
    """Refuse goals, pruner and sampler that do not go together (one line naming the option)."""
    if len(objectives) > 1 and sampler == "cmaes":
        raise ArgumentError("sampler", sampler, "a multi-objective study needs tpe, nsga2 or random")
    if pruner is not None and pruner != "none":
        if len(objectives) > 1:
            raise ArgumentError(
                "pruner", pruner, "needs a single goal (Optuna prunes single-objective studies only)"
            )
        if objectives[0] not in ("score", "mean", "minimum") or kind != "simulation":
            raise ArgumentError(
                "pruner", pruner, "needs the simulated score as the goal (the simulation objective)"
            )


def _existing_config(study_name: str, st: Any) -> dict[str, Any] | None:
    """The configuration of an existing study of that name (None when there is none yet)."""
    import optuna

    try:
        s = optuna.load_study(study_name=study_name, storage=st)
    except KeyError:
        return None
    return s.user_attrs.get(CONFIG_ATTR)


def _recorded_base(old: Mapping[str, Any]) -> GripperDesign:
    """The base design a study recorded (studies before it: the paper's with the recorded constants)."""
    if old.get(_BASE_KEY):
        return GripperDesign.from_mm(**old[_BASE_KEY])
    return GripperDesign.from_mm(
        **{**GripperDesign.paper_optimum().to_mm(), **(old.get("constants_mm") or {})}
    )


def _recorded_space(old: Mapping[str, Any]) -> SearchSpace:
    """The search space a study recorded (studies before it: Table I)."""
    rec = old.get(_SPACE_KEY)
    return default_space() if not rec else SearchSpace.from_dict(rec, source="the study")


def _study_settings(
    study_name: str,
    old: Mapping[str, Any] | None,
    space: SearchSpace | None,
    base: GripperDesign | None,
    constants: Mapping[str, Any],
    objectives: tuple[str, ...] | None,
    pruner: Any,
    objects: Sequence[str] | None,
) -> tuple[SearchSpace, GripperDesign, tuple[str, ...], dict[str, Any] | None]:
    """Space, base, goals and pruner of this run: those given, else the study's, else the defaults."""
    if old is not None:
        space = space if space is not None else _recorded_space(old)
        if base is None:
            base = _recorded_base(old)
        objectives = objectives if objectives is not None else tuple(old.get("objectives") or ("score",))
        if pruner is None:
            pruner = old.get("pruner")
    space = space if space is not None else default_space()
    base = resolve_base_design(base, constants)
    space.check(base)
    return space, base, objectives or ("score",), pruner_config(pruner, _n_objects(objects))


def _n_objects(objects: Sequence[Any] | None) -> int:
    """How many objects the study scores (the paper's seven by default): the staged objective's steps."""
    if objects is not None and not isinstance(objects, str):
        return max(1, len(objects))
    from planar_sim.objects import PAPER_OBJECTS

    return len(PAPER_OBJECTS)


#: Config keys of the search space, the base design, the goals and the pruner.
_SPACE_KEY, _BASE_KEY = "search_space", "base_design_mm"


def _space_config(
    space: SearchSpace, base: GripperDesign, objectives: tuple[str, ...], pruner: dict[str, Any] | None
) -> dict[str, Any]:
    """What a new study records about its space, base, goals and pruner (goals and pruner only when set)."""
    out: dict[str, Any] = {_SPACE_KEY: space.to_dict(), _BASE_KEY: base.to_mm()}
    if objectives != ("score",):
        out["objectives"] = list(objectives)
    if pruner is not None:
        out["pruner"] = dict(pruner)
    return json_safe(out)


def _check_space_join(
    study_name: str,
    old: Mapping[str, Any],
    space: SearchSpace,
    base: GripperDesign,
    objectives: tuple[str, ...],
    pruner: dict[str, Any] | None,
) -> None:
    """Refuse (:class:`StudyError`) a run with another space, base, goals or pruner than the study's."""
    recorded = old.get(_SPACE_KEY) or default_space().to_dict()
    diff = space.difference(recorded)
    if diff:
        raise StudyError(
            f"study {study_name!r} was created with another search space: {'; '.join(diff[:4])}"
            + (f" (+{len(diff) - 4} more)" if len(diff) > 4 else "")
            + " (give the study's own space, or none, to resume it)"
        )
    old_base = _recorded_base(old).to_mm()
    new_base = base.to_mm()
    bdiff = [
        f"{k} {old_base[k]!r} in the study, {new_base[k]!r} in this run"
        for k in new_base
        if k not in space.searched and k not in space.fixed_values and old_base.get(k) != new_base[k]
    ]
    if bdiff:
        raise StudyError(
            f"study {study_name!r} was created with another base design: {'; '.join(bdiff[:4])} "
            "(mm convention; give the study's own base design, or none, to resume it)"
        )
    old_obj = tuple(old.get("objectives") or ("score",))
    if old_obj != tuple(objectives):
        raise StudyError(
            f"study {study_name!r} was created with objectives {','.join(old_obj)}; this run asks "
            f"{','.join(objectives)}"
        )
    old_pr = old.get("pruner")
    if json_safe(pruner) != old_pr:
        name = lambda p: "none" if not p else p.get("name")  # noqa: E731
        raise StudyError(
            f"study {study_name!r} was created with pruner {name(old_pr)} {old_pr or ''}; this run asks "
            f"{name(pruner)} {pruner or ''}".rstrip()
        )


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
