"""A study's recorded configuration, and the checks of a run that creates or joins it.

:func:`analysis.study.optimize` records how a new study's scores are made
(:func:`_new_config`: objective, objects, trials, seeds, engines, space, base
design, protocol, randomization) and refuses, before it starts any worker, a
run that would join a study with settings that make the scores incomparable
(:func:`_check_join`, :func:`_check_space_join`) or goals that cannot work
together (:func:`_check_goals`). Lengths in the record are mm (the trial
record convention), SI everywhere else.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from datetime import UTC, datetime
from typing import Any

from tendon_model.design import OPTIMIZED, GripperDesign
from tendon_model.errors import ArgumentError

from .._util import check_float, check_int, json_safe, versions
from ._objective import CONFIG_ATTR
from ._protocol import check_protocol, check_randomization
from ._searchspace import SearchSpace, default_space, resolve_base_design
from ._space import load_warm_start
from ._stages import pruner_config
from ._storage import StudyError

#: Keys of the recorded search space and base design in a study's configuration.
_SPACE_KEY, _BASE_KEY = "search_space", "base_design_mm"


#: Config keys that must match for a run to join a study (``eval_seed``: the study's is kept).
_COMPARED_CONFIG = ("objective", "objects", "trials_per_object", "constants_mm", "engines")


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


#: Longest heartbeat interval, s: a dead worker's trial is failed after 4 intervals at most.
MAX_HEARTBEAT: int = 3600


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
