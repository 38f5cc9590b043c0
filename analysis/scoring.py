"""Grasp scores of a design over an object set (the paper's eq. 11 and its alternatives).

A design is scored by simulating ``trials`` grasp trials of each object
(:func:`planar_sim.run_trial`) and combining the lift heights h (m):

- ``score``: the paper's eq. 11, ``prod_i (1 + mean_j h_ij)``, dimensionless;
- ``mean``: ``mean_i mean_j h_ij``, m (the paper's first alternative);
- ``minimum``: ``min_i mean_j h_ij``, m (its second alternative).

Invalid trials (the simulation became unphysical) are never scored as if
they were valid. The rule: a design with at least one invalid trial is
flagged ``valid=False`` and its ``score``, ``mean`` and ``minimum`` are NaN.
What the valid trials alone give is kept apart, in ``score_valid_trials``
(objects without any valid trial count as height 0 there), for a caller
who decides to use it knowingly.

Seeds: trial j of object i (its index in ``objects``) draws everything from
``numpy.random.SeedSequence([seed, i, j])``: its first child seeds the
simulation, its second the domain randomization. A score is therefore the
same, bit for bit, whatever the executor and the number of workers.

Branched lifts: the simulation seed draws only the lift's disturbance, so
without a randomization the trials of one object share their closing and
hold. :func:`score_design` then sends one task per object, which simulates
the closing once and branches the lifts (:func:`planar_sim.run_trials`);
each trial equals the unbranched one bit for bit. With a randomization (the
robust objective changes frictions, mass and placement, which act on the
closing) or a replacement ``trial_fn``, each trial is its own task.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from planar_sim.randomize import ROBUST_RANDOMIZATION, Randomization, apply_randomization
from tendon_model.design import GripperDesign
from tendon_model.errors import ArgumentError, UnknownKeyError

from ._util import check_int, check_workers, versions
from .batch import map_tasks
from .design_score import SCORE_KINDS, DesignScore, ObjectScore, combine_scores

__all__ = [
    "Randomization",
    "ROBUST_RANDOMIZATION",
    "apply_randomization",
    "ObjectScore",
    "DesignScore",
    "ScoreFunction",
    "score_design",
    "score_design_staged",
    "trial_seeds",
    "combine_scores",
    "SCORE_KINDS",
]


def trial_seeds(seed: int, object_index: int, trial_index: int) -> tuple[int, np.random.SeedSequence]:
    """Seeds of one trial, derived from the base seed.

    Parameters
    ----------
    seed : int
        Base seed (>= 0).
    object_index, trial_index : int
        Position of the object in the object list and of the trial, from 0.

    Returns
    -------
    (int, numpy.random.SeedSequence)
        The simulation seed (a 32-bit integer) and the seed sequence of the
        trial's domain randomization.
    """
    sim, rand = np.random.SeedSequence([int(seed), int(object_index), int(trial_index)]).spawn(2)
    return int(sim.generate_state(1, dtype=np.uint32)[0]), rand


def _protocol_dict(protocol: Any) -> dict[str, Any] | None:
    if protocol is None:
        return None
    if hasattr(protocol, "to_dict"):
        return protocol.to_dict()
    if dataclasses.is_dataclass(protocol):
        return dataclasses.asdict(protocol)
    return {"repr": repr(protocol)}


def _default_trial_fn() -> Callable[..., Any]:
    """The trial function of a score without ``trial_fn`` (tests replace it here)."""
    from planar_sim.trial import run_trial

    return run_trial


def _run_one(
    trial_fn: Callable | None,
    design: GripperDesign,
    obj: str,
    protocol: Any,
    sim_seed: int,
    randomization: Randomization | None,
    rand_seq: np.random.SeedSequence,
    engine: Any = None,
) -> dict[str, Any]:
    """One trial, run wherever the executor puts it; returns a small picklable dict."""
    fn = trial_fn or _default_trial_fn()
    drawn = randomization.draw(rand_seq) if randomization is not None else {}
    proto, obj_arg = apply_randomization(protocol, obj, drawn)
    kw: dict[str, Any] = {"protocol": proto} if proto is not None else {}
    if engine is not None:
        kw["engine"] = engine
    return _row(fn(design, obj_arg, seed=sim_seed, **kw), drawn)


def _row(r: Any, drawn: dict[str, float]) -> dict[str, Any]:
    """A trial result as the small picklable dict a score is built from (a non-finite lift is invalid)."""
    outcome = str(r.outcome)
    h = float(r.lift_height)
    if outcome != "invalid" and not math.isfinite(h):
        outcome, why = "invalid", f"non-finite lift height {h}"
    else:
        why = getattr(r, "invalid_reason", None)
    return {
        "lift_height": h if outcome != "invalid" else math.nan,
        "outcome": outcome,
        "invalid_reason": why if outcome == "invalid" else None,
        "drawn": drawn,
    }


def _run_object(
    design: GripperDesign, obj: str, protocol: Any, sim_seeds: list[int], engine: Any = None
) -> list[dict[str, Any]]:
    """All trials of one object that differ only in their seed, the closing simulated once.

    :func:`planar_sim.run_trials` branches the lifts from the shared closing; each result
    equals the unbranched trial bit for bit.
    """
    from planar_sim.trial import run_trials

    return [_row(r, {}) for r in run_trials(design, obj, protocol, seeds=sim_seeds, engine=engine)]


def _resolve_objects(objects: Sequence[Any] | None) -> list[Any]:
    """Object specs (strings or ObjectSpec) checked by the simulator's parser; default the paper's seven."""
    from planar_sim.objects import PAPER_OBJECTS, parse_object, scenario_objects

    if objects is None:
        objects = PAPER_OBJECTS
    if isinstance(objects, str) or dataclasses.is_dataclass(objects):
        objects = [objects]
    # A set name ("prototype", "paper") stands for its objects.
    objects = [o for x in objects for o in (scenario_objects([x]) if isinstance(x, str) else [x])]
    objs = [o if dataclasses.is_dataclass(o) else str(o).strip() for o in objects]
    if not objs:
        raise ArgumentError("objects", objs, "must hold at least one object")
    for o in objs:
        parse_object(o)
    return objs


def _object_name(obj: Any) -> str:
    return obj if isinstance(obj, str) else str(getattr(obj, "name", "") or obj.spec())


def score_design(
    design: GripperDesign,
    objects: Sequence[Any] | None = None,
    trials: int = 4,
    seed: int = 0,
    protocol: Any = None,
    executor: cf.Executor | None = None,
    randomize: Randomization | None = None,
    workers: int = 1,
    progress: bool | None = False,
    trial_fn: Callable[..., Any] | None = None,
    engine: Any = None,
) -> DesignScore:
    """Score a design by simulating ``trials`` grasp trials of each object.

    Parameters
    ----------
    design : GripperDesign
        The design (SI).
    objects : sequence of str or planar_sim.ObjectSpec, optional
        Objects (spec strings such as ``"box:50x10"``, ``"cyl:20"``, ``"sheet:150x3@rubber"``
        in mm, or specs; a name of :data:`planar_sim.objects.SCENARIO_SETS` such as
        ``"prototype"`` stands for its objects); default the paper's seven,
        :data:`planar_sim.PAPER_OBJECTS`.
    trials : int
        Trials per object (>= 1), the paper's m = 4.
    seed : int
        Base seed (>= 0); see the module notes for how trial seeds derive from it.
    protocol : planar_sim.TrialProtocol, optional
        Trial protocol; default ``TrialProtocol()`` (with a ``trial_fn`` and no
        randomization, ``None`` is passed on as no protocol at all).
    executor : concurrent.futures.Executor, optional
        Where to run the trials (e.g. a process pool or a dask client's executor).
    randomize : Randomization, optional
        Domain randomization drawn per trial from the trial's seed (e.g.
        :data:`ROBUST_RANDOMIZATION`); applied with :func:`apply_randomization`.
    workers : int
        Without an executor: 1 runs the trials in this process (the default,
        since a score is often one row of a larger batch); more starts a
        process pool of that size for this call.
    progress : bool or None
        Show a tqdm bar over the trials on stderr (None: only when stderr is a terminal).
    trial_fn : callable, optional
        ``trial_fn(design, obj, protocol=..., seed=...)`` returning an object
        with ``lift_height`` (m), ``outcome`` and ``invalid_reason``; default
        :func:`planar_sim.run_trial`. Must be picklable for process executors.
    engine : str or planar_sim.engine.EngineSettings, optional
        The physics engine of the trials: ``"pymunk"`` (default) or ``"mujoco"``, or an
        engine's settings; passed on to ``trial_fn`` as ``engine=`` when given.

    Returns
    -------
    DesignScore
    """
    if not isinstance(design, GripperDesign):
        raise TypeError(f"design must be a GripperDesign, got {type(design).__name__}")
    check_int("trials", trials, 1)
    check_int("seed", seed, 0)
    check_workers(workers)
    objs = _resolve_objects(objects)
    eng = _trial_engine(engine)
    if protocol is None and (trial_fn is None or randomize is not None):
        from planar_sim.protocol import TrialProtocol

        protocol = TrialProtocol()
    t0 = time.perf_counter()
    tasks, where = [], []
    for i, o in enumerate(objs):
        for j in range(trials):
            sim_seed, rand_seq = trial_seeds(seed, i, j)
            tasks.append((trial_fn, design, o, protocol, sim_seed, randomize, rand_seq, eng))
            where.append((i, j, sim_seed))
    res: list[dict[str, Any] | None] = [None] * len(tasks)
    pool = workers if executor is None else None
    if executor is None and workers > 1 and trial_fn is None:
        # Bind the scalar model here, before the pool forks: its workers inherit it. From
        # tendon_model.scalar, not tendon_model.compiled, which would import sympy (0.7 s).
        from tendon_model.scalar import scalar_model

        scalar_model(design)
    from planar_sim.trial import run_trial

    plain = trial_fn is None and _default_trial_fn() is run_trial
    if plain and (randomize is None or not randomize.active) and trials > 1:
        # The seeds draw only the lift: one task per object, its lifts branched from one closing.
        groups = [
            (design, o, protocol, [where[k][2] for k in range(len(tasks)) if where[k][0] == i], eng)
            for i, o in enumerate(objs)
        ]
        for i, rows in map_tasks(_run_object, groups, executor, pool, progress=progress, desc="objects"):
            for j, r in enumerate(rows):
                res[i * trials + j] = r
    else:
        for k, r in map_tasks(_run_one, tasks, executor, pool, progress=progress, desc="trials"):
            res[k] = r
    per_obj = []
    for i, o in enumerate(objs):
        rows = [(res[k], where[k][2]) for k in range(len(tasks)) if where[k][0] == i]
        per_obj.append(
            ObjectScore(
                object=_object_name(o),
                lift_heights=[r["lift_height"] for r, _ in rows],
                outcomes=[r["outcome"] for r, _ in rows],
                invalid_reasons=[r["invalid_reason"] for r, _ in rows],
                seeds=[s for _, s in rows],
                randomized=[r["drawn"] for r, _ in rows],
            )
        )
    return _design_score(design, per_obj, trials, seed, protocol, randomize, eng, t0)


@dataclass(frozen=True)
class ScoreFunction:
    """A design vector -> scores function for :func:`~analysis.batch.evaluate_batch`.

    ``f(x)`` builds ``GripperDesign.from_vector(x, **constants)`` and returns
    ``[score, mean, minimum, n_invalid, h_1, ..., h_n]`` (score dimensionless,
    heights in m), scoring in the calling process (the batch parallelizes over
    designs).

    Parameters
    ----------
    objects : tuple of str, optional
        Object specs; default the paper's seven.
    trials : int
        Trials per object.
    seed : int
        Base seed, the same for every design (common random numbers).
    protocol : planar_sim.TrialProtocol, optional
        Trial protocol.
    randomize : Randomization, optional
        Domain randomization.
    invalid : {"nan", "valid_trials"}
        What a design with invalid trials returns: NaN scores (the default
        rule), or the scores of its valid trials alone (for methods such as
        Morris that cannot take NaN; the column ``n_invalid`` tells which).
    constants : tuple of (str, value)
        Non-optimized design fields (SI), e.g. ``(("x_max", 0.015),)``.
    trial_fn : callable, optional
        Replacement for :func:`planar_sim.run_trial` (tests).
    engine : str or planar_sim.engine.EngineSettings, optional
        The physics engine (default Pymunk).
    """

    objects: tuple[str, ...] | None = None
    trials: int = 4
    seed: int = 0
    protocol: Any = None
    randomize: Randomization | None = None
    invalid: str = "nan"
    constants: tuple[tuple[str, Any], ...] = ()
    trial_fn: Callable[..., Any] | None = None
    engine: Any = None

    def __post_init__(self) -> None:
        if self.invalid not in ("nan", "valid_trials"):
            raise UnknownKeyError("invalid rule", self.invalid, ["nan", "valid_trials"])
        object.__setattr__(self, "objects", tuple(_resolve_objects(self.objects)))

    @property
    def output_names(self) -> list[str]:
        """Names of the outputs, in order."""
        return ["score", "mean", "minimum", "n_invalid", *(f"h[{_object_name(o)}]" for o in self.objects)]

    @property
    def output_units(self) -> list[str]:
        """SI unit of each output ("1": dimensionless), for the headers of results tables."""
        return ["1", "m", "m", "1", *("m" for _ in self.objects)]

    desc = "designs"

    def config(self) -> dict[str, Any]:
        """The evaluation settings that enter batch row keys."""
        return {
            "kind": "score",
            "objects": [o if isinstance(o, str) else repr(o) for o in self.objects],
            "trials": self.trials,
            "seed": self.seed,
            "protocol": _protocol_dict(self.protocol),
            "randomize": self.randomize.to_dict() if self.randomize else None,
            "invalid": self.invalid,
            "constants": [list(c) for c in self.constants],
            "trial_fn": getattr(self.trial_fn, "__qualname__", None),
            **({"engine": _engine_dict(self.engine)} if self.engine is not None else {}),
        }

    def __call__(self, x: np.ndarray) -> np.ndarray:
        design = GripperDesign.from_vector(x, **dict(self.constants))
        s = score_design(
            design,
            self.objects,
            self.trials,
            self.seed,
            self.protocol,
            randomize=self.randomize,
            trial_fn=self.trial_fn,
            engine=self.engine,
        )
        if s.valid or self.invalid == "nan":
            c = s._combined()
            hs = [o.mean_lift_height for o in s.objects]
        else:
            c = s.score_valid_trials
            hs = [o.mean_valid_lift_height for o in s.objects]
        return np.array([c["score"], c["mean"], c["minimum"], s.n_invalid, *hs], dtype=float)


def _design_score(
    design: GripperDesign,
    per_obj: list[ObjectScore],
    trials: int,
    seed: int,
    protocol: Any,
    randomize: Randomization | None,
    eng: Any,
    t0: float,
) -> DesignScore:
    """The :class:`DesignScore` of finished trials, with the versions and engine that made them."""
    return DesignScore(
        design=design,
        objects=per_obj,
        trials=int(trials),
        seed=int(seed),
        protocol=_protocol_dict(protocol),
        randomization=randomize.to_dict() if randomize is not None else None,
        versions=versions(*(("mujoco",) if eng is not None and eng.name == "mujoco" else ())),
        wall_time=time.perf_counter() - t0,
        engine=eng.name if eng is not None else "pymunk",
        engine_settings=eng.to_dict() if eng is not None and eng.name != "pymunk" else {},
    )


def _trial_engine(engine: Any) -> Any:
    """The engine settings to pass on to the trials, None for the default (Pymunk: a trial
    function need not know engines); a missing engine package is refused here, in one line,
    rather than in every worker."""
    if engine is None:
        return None
    from planar_sim.engine import engine_settings

    eng = engine_settings(engine).check_available()
    return None if eng.name == "pymunk" else eng


def _engine_dict(engine: Any) -> dict[str, Any]:
    """An engine given by name or settings as its settings dict (batch row keys, records)."""
    from planar_sim.engine import engine_settings

    return engine_settings(engine).to_dict()


def score_design_staged(
    design: GripperDesign,
    objects: Sequence[Any] | None = None,
    trials: int = 4,
    seed: int = 0,
    protocol: Any = None,
    randomize: Randomization | None = None,
    trial_fn: Callable[..., Any] | None = None,
    order: Sequence[int] | None = None,
    on_step: Callable[[int, float, list[dict[str, Any]]], None] | None = None,
    engine: Any = None,
) -> DesignScore:
    """:func:`score_design` in two stages, for a pruner to stop a bad design early.

    Stage 1 runs trial 0 of each object, in ``order``; after the k-th object
    ``on_step(k, value, done)`` is called with ``k`` from 1, the partial eq. 11
    ``value = prod (1 + h_i0)`` over the objects done so far (dimensionless) and
    their rows (``object``, ``lift_height`` m, ``outcome``); it may raise (e.g.
    ``optuna.TrialPruned``) to stop. Stage 2 runs trials 1 .. ``trials - 1`` of
    every object. Each trial has the seeds it has in :func:`score_design`
    (``trial_seeds(seed, i, j)`` with ``i`` the object's position in ``objects``),
    and branched lifts equal unbranched trials bit for bit, so the returned score
    equals ``score_design(design, objects, trials, seed, protocol, randomize=...)``.

    Parameters
    ----------
    design, objects, trials, seed, protocol, randomize, trial_fn
        As :func:`score_design` (runs in this process).
    order : sequence of int, optional
        Object indices in the order stage 1 runs them (default the list order).
    on_step : callable, optional
        Called after each object of stage 1, see above.
    engine : str or planar_sim.engine.EngineSettings, optional
        The physics engine (as :func:`score_design`).

    Returns
    -------
    DesignScore
    """
    if not isinstance(design, GripperDesign):
        raise TypeError(f"design must be a GripperDesign, got {type(design).__name__}")
    check_int("trials", trials, 1)
    check_int("seed", seed, 0)
    objs = _resolve_objects(objects)
    order = list(range(len(objs))) if order is None else [int(i) for i in order]
    if sorted(order) != list(range(len(objs))):
        raise ArgumentError("order", order, f"must list each object index 0..{len(objs) - 1} once")
    eng = _trial_engine(engine)
    if protocol is None and (trial_fn is None or randomize is not None):
        from planar_sim.protocol import TrialProtocol

        protocol = TrialProtocol()
    from planar_sim.trial import run_trial

    plain = (
        trial_fn is None and _default_trial_fn() is run_trial and (randomize is None or not randomize.active)
    )
    t0 = time.perf_counter()
    seeds = {(i, j): trial_seeds(seed, i, j) for i in range(len(objs)) for j in range(trials)}

    def run(i: int, js: list[int]) -> list[dict[str, Any]]:
        if plain and len(js) > 1:
            return _run_object(design, objs[i], protocol, [seeds[i, j][0] for j in js], eng)
        return [
            _run_one(trial_fn, design, objs[i], protocol, seeds[i, j][0], randomize, seeds[i, j][1], eng)
            for j in js
        ]

    res: dict[tuple[int, int], dict[str, Any]] = {}
    done: list[dict[str, Any]] = []
    value = 1.0
    for k, i in enumerate(order, start=1):
        (r,) = run(i, [0])
        res[i, 0] = r
        value *= 1.0 + r["lift_height"]
        done.append(
            {"object": _object_name(objs[i]), "lift_height": r["lift_height"], "outcome": r["outcome"]}
        )
        if on_step is not None:
            on_step(k, value, list(done))
    if trials > 1:
        for i in order:
            for j, r in zip(range(1, trials), run(i, list(range(1, trials))), strict=True):
                res[i, j] = r
    per_obj = [
        ObjectScore(
            object=_object_name(o),
            lift_heights=[res[i, j]["lift_height"] for j in range(trials)],
            outcomes=[res[i, j]["outcome"] for j in range(trials)],
            invalid_reasons=[res[i, j]["invalid_reason"] for j in range(trials)],
            seeds=[seeds[i, j][0] for j in range(trials)],
            randomized=[res[i, j]["drawn"] for j in range(trials)],
        )
        for i, o in enumerate(objs)
    ]
    return _design_score(design, per_obj, trials, seed, protocol, randomize, eng, t0)
