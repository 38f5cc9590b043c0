"""What a study's trial evaluates: the simulation or the analytic objective, and the record of how.

:func:`resolve_objective` is the one place that tells the objectives apart:
``None`` or ``"simulation"`` is the simulator (:class:`SimulationObjective`,
the one wrapper around :func:`analysis.scoring.score_design`), ``"analytic"``
or an :class:`AnalyticObjective` the cheap stand-in (no simulator, no
protocol), any other callable a custom objective.

Comparable scores
-----------------
A study's configuration (user attribute ``crawlergrip_config``,
:data:`CONFIG_ATTR`) records how scores are made: objective, objects, trials
per object, scoring seed, constants and the simulation protocol
(``protocol``: every field of :class:`planar_sim.protocol.TrialProtocol`) and
the domain randomization of the robust objective (``randomization``, null
without one). A run that joins the study with any of these different is
refused with a :class:`~analysis.study.StudyError` naming what differs
(:func:`check_protocol`, :func:`check_randomization`). Studies created before
the protocol was recorded have no ``protocol`` entry and are joined as
compatible; studies created before the randomization was recorded were
scored without one. Each trial also records ``protocol`` = ``{"dt": s,
"hash": ...}`` (:func:`protocol_hash`) next to ``versions``. The analytic
objective uses no simulator: its studies record ``protocol`` as null.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import socket
import time
import traceback
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tendon_model.design import DESIGN_SPACE, DesignSpace, GripperDesign
from tendon_model.errors import ArgumentError, DesignError, UnknownKeyError

from .._util import check_float, check_int, json_safe, versions
from ..scoring import combine_scores
from ._space import design_mm, suggest_design
from ._storage import StudyError
from ._workers import BUDGET_FAIL_ATTR, SurplusTrial, budget_count, fail_lost_local_trials

__all__ = [
    "AnalyticObjective",
    "AnalyticScore",
    "SimulationObjective",
    "TrialObjective",
    "CONFIG_ATTR",
    "ROBUST_BY_DEFAULT",
    "MAX_ANALYTIC_DELAY",
    "resolve_objective",
    "resolve_randomize",
    "protocol_config",
    "protocol_hash",
    "check_protocol",
    "check_randomization",
    "default_rules",
    "OBJECT_COST_ORDER",
    "OBJECT_INFO_ORDER",
    "STAGE_ORDERS",
    "PRUNERS",
    "stage_order",
    "pruner_config",
    "make_pruner",
    "trial_value",
]

#: The study user attribute that holds its configuration.
CONFIG_ATTR = "crawlergrip_config"
#: Config key of the simulation protocol (absent in studies created before it was recorded).
_PROTOCOL_KEY = "protocol"
#: Config key of the domain randomization of the scores (absent: none, as before it existed).
_RANDOMIZATION_KEY = "randomization"
#: Whether a new study uses the robust objective (scores under
#: :data:`analysis.scoring.ROBUST_RANDOMIZATION`) when ``optimize`` is not told
#: (``randomize=None``; ``crawlergrip optimize`` without ``--robust``/``--no-robust``).
ROBUST_BY_DEFAULT: bool = False
#: Longest sleep of one analytic evaluation, s.
MAX_ANALYTIC_DELAY: float = 3600.0
#: Object names used by :class:`AnalyticObjective` (the paper's seven).
_ANALYTIC_OBJECTS = ("box:50x10", "box:50x30", "box:150x10", "box:150x30", "cyl:8", "cyl:20", "cyl:80")


@dataclass
class AnalyticScore:
    """Score of :class:`AnalyticObjective`, shaped like :class:`analysis.scoring.DesignScore`.

    Attributes
    ----------
    design : GripperDesign
        The design scored (SI).
    objects : list of dict
        Per object: ``object``, ``mean_lift_height`` (m), ``lift_heights`` (m), ``outcomes``, ``seeds``.
    seed : int
        Seed of the noise.
    wall_time : float
        Time of the evaluation, s.
    score, mean, minimum : float
        :func:`analysis.scoring.combine_scores` of the per-object mean heights: eq. 11
        ``prod_i (1 + mean h_i)`` (dimensionless), their mean and their minimum (m).
    valid : bool
        Always True.
    """

    design: GripperDesign
    objects: list[dict[str, Any]]
    seed: int
    wall_time: float
    score: float = field(init=False)
    mean: float = field(init=False)
    minimum: float = field(init=False)
    valid: bool = field(default=True, init=False)

    def __post_init__(self) -> None:
        scores = combine_scores([o["mean_lift_height"] for o in self.objects])
        self.score, self.mean, self.minimum = scores["score"], scores["mean"], scores["minimum"]

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict with the keys of ``DesignScore.to_dict``."""
        return {
            "score": self.score,
            "mean": self.mean,
            "minimum": self.minimum,
            "valid": True,
            "n_invalid": 0,
            "objects": self.objects,
            "seed": self.seed,
            "wall_time_s": self.wall_time,
        }


@dataclass(frozen=True)
class AnalyticObjective:
    """A cheap, smooth stand-in for the simulator, for testing storages and workers.

    Each object's "lift height" (m) is a Gaussian bump in the unit cube of the
    search box, highest near the paper's optimum, with a per-object width, plus
    seeded noise; nothing physical. Picklable, so worker processes can use it.

    Parameters
    ----------
    delay_s : float
        Sleep per evaluation, s (to mimic an expensive simulation), in [0, :data:`MAX_ANALYTIC_DELAY`].
    noise : float
        Standard deviation of the per-trial noise on each height, m (>= 0).
    trials : int
        Noisy "trials" per object.
    seed : int
        Seed of the noise (the same for every design: common random numbers).
    objects : tuple of str, optional
        Object names; default the paper's seven.
    """

    delay_s: float = 0.0
    noise: float = 0.0
    trials: int = 1
    seed: int = 0
    objects: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        check_float("delay_s", self.delay_s, 0, MAX_ANALYTIC_DELAY, what="s")
        check_float("noise", self.noise, 0, what="m")
        check_int("trials", self.trials, 1)
        check_int("seed", self.seed, 0)

    def __call__(self, design: GripperDesign) -> AnalyticScore:
        t0 = time.perf_counter()
        if self.delay_s > 0:
            time.sleep(self.delay_s)
        u = DESIGN_SPACE.to_unit(design.to_vector())[0]
        target = DESIGN_SPACE.to_unit(GripperDesign.paper_optimum().to_vector())[0]
        objs = tuple(self.objects) if self.objects else _ANALYTIC_OBJECTS
        rng = np.random.default_rng(self.seed)
        out = []
        for i, name in enumerate(objs):
            width = 0.15 + 0.05 * i
            h0 = 3.0 * math.exp(-float(np.sum((u - target) ** 2)) / (2 * width**2))
            heights = [max(0.0, h0 + self.noise * float(rng.standard_normal())) for _ in range(self.trials)]
            out.append(
                {
                    "object": name,
                    "mean_lift_height": float(np.mean(heights)),
                    "lift_heights": heights,
                    "outcomes": ["analytic"] * self.trials,
                    "seeds": [self.seed] * self.trials,
                }
            )
        return AnalyticScore(design=design, objects=out, seed=self.seed, wall_time=time.perf_counter() - t0)


@dataclass(frozen=True)
class SimulationObjective:
    """:func:`analysis.scoring.score_design` with fixed objects, trials, seed, protocol and randomization.

    The study's objective and the re-scoring of its best designs both score
    through it. Picklable (for worker processes).

    Attributes
    ----------
    objects : tuple of str or None
        Object specs; None: the paper's seven.
    trials : int
        Trials per object.
    seed : int
        Base scoring seed.
    protocol : planar_sim.protocol.TrialProtocol, optional
        How a trial runs (default ``TrialProtocol()``).
    randomize : analysis.scoring.Randomization, optional
        Domain randomization of each trial.
    trial_fn : callable, optional
        Replacement for :func:`planar_sim.run_trial` (tests).
    engine : str or planar_sim.engine.EngineSettings, optional
        The physics engine of a one-engine objective (default Pymunk).
    engines : tuple
        Two or more engines (names or settings): the design is scored in each and the value is
        :class:`analysis.engines.EnsembleScore` (the smallest of score / reference score).
    reference_scores : tuple of float
        With ``engines``: the reference design's score in each (the paper design on the study's
        base, at the study's settings and seeds), recorded when the study is created.
    """

    objects: tuple[str, ...] | None
    trials: int
    seed: int
    protocol: Any = None
    randomize: Any = None
    trial_fn: Callable[..., Any] | None = None
    engine: Any = None
    engines: tuple = ()
    reference_scores: tuple = ()

    def score_in(self, design: GripperDesign, engine: Any, executor: Any = None) -> Any:
        """The design's :class:`~analysis.scoring.DesignScore` in one engine."""
        from ..scoring import score_design

        return score_design(
            design,
            objects=self.objects,
            trials=self.trials,
            seed=self.seed,
            protocol=self.protocol,
            executor=executor,
            randomize=self.randomize,
            trial_fn=self.trial_fn,
            engine=engine,
        )

    def __call__(self, design: GripperDesign, executor: Any = None) -> Any:
        """The design's :class:`~analysis.scoring.DesignScore` (or, over several engines, an
        :class:`~analysis.engines.EnsembleScore`); trials on ``executor`` when given."""
        if len(self.engines) >= 2:
            return self.ensemble([self.score_in(design, e, executor) for e in self.engines])
        return self.score_in(design, self.engine, executor)

    def ensemble(self, runs: list[Any]) -> Any:
        """The :class:`~analysis.engines.EnsembleScore` of one design's runs in :attr:`engines`."""
        from ..engines import EnsembleScore

        names = tuple(r.engine for r in runs)
        return EnsembleScore(names, list(runs), tuple(float(x) for x in self.reference_scores))


def objective_kind(objective: Any) -> str:
    """``"simulation"``, ``"analytic"`` or ``"custom"`` for ``optimize(objective=...)``.

    Parameters
    ----------
    objective : None, {"simulation", "analytic"} or callable
        ``None`` is the simulation objective; an :class:`AnalyticObjective` is ``"analytic"``.
    """
    if objective is None or objective == "simulation":
        return "simulation"
    if objective == "analytic" or isinstance(objective, AnalyticObjective):
        return "analytic"
    if isinstance(objective, str):
        raise UnknownKeyError("objective", objective, ["simulation", "analytic", "(a callable)"])
    if not callable(objective):
        raise ArgumentError("objective", type(objective).__name__, "must be callable (design -> score)")
    return "custom"


def resolve_objective(
    objective: Any,
    objects: Sequence[str] | None,
    trials_per_object: int,
    seed: int,
    protocol: Any = None,
    randomize: Any = None,
    engines: tuple = (),
    reference_scores: tuple = (),
) -> tuple[Callable[[GripperDesign], Any], str]:
    """The evaluation ``design -> score`` of ``optimize(objective=...)`` and the name the study records.

    Parameters
    ----------
    objective : None, {"simulation", "analytic"} or callable
        As :func:`analysis.study.optimize`.
    objects : sequence of str, optional
        Object specs; default the paper's seven.
    trials_per_object : int
        Trials per object.
    seed : int
        Scoring seed.
    protocol, randomize
        The simulation objective's protocol and randomization.
    engines, reference_scores
        The simulation objective's engines (one: that engine; two or more: the ensemble value)
        and, for two or more, the reference design's score in each.

    Returns
    -------
    (callable, str)
        The evaluation and ``"simulation"``, ``"analytic"`` or the callable's name.
    """
    kind = objective_kind(objective)
    if kind == "simulation":
        objs = tuple(objects) if objects is not None else None
        if len(engines) == 1:
            return SimulationObjective(
                objs, trials_per_object, seed, protocol, randomize, engine=engines[0]
            ), ("simulation")
        return SimulationObjective(
            objs,
            trials_per_object,
            seed,
            protocol,
            randomize,
            engines=tuple(engines),
            reference_scores=tuple(reference_scores),
        ), "simulation"
    if objective == "analytic":
        objs = tuple(objects) if objects else None
        return AnalyticObjective(trials=trials_per_object, seed=seed, objects=objs), "analytic"
    return objective, str(getattr(objective, "__name__", None) or type(objective).__name__)


def resolve_randomize(randomize: Any, kind: str) -> Any:
    """The Randomization a study's scores use (or None) from ``optimize(randomize=...)``.

    Parameters
    ----------
    randomize : None, bool, "robust" or analysis.scoring.Randomization
        As :func:`analysis.study.optimize`.
    kind : str
        :func:`objective_kind` of the objective; only the simulation objective is randomized.
    """
    from ..scoring import ROBUST_RANDOMIZATION, Randomization

    simulation = kind == "simulation"
    if randomize is None:  # not asked: the default, for the simulation objective only
        return ROBUST_RANDOMIZATION if ROBUST_BY_DEFAULT and simulation else None
    if randomize is False:
        return None
    if randomize is True or randomize == "robust":
        randomize = ROBUST_RANDOMIZATION
    if not isinstance(randomize, Randomization):
        raise ArgumentError(
            "randomize", type(randomize).__name__, "must be None, True/False, 'robust' or a Randomization"
        )
    if not randomize.active:
        return None
    if not simulation:
        raise ArgumentError(
            "randomize", True, "needs the simulation objective (it randomizes the simulator's trials)"
        )
    return randomize


def default_rules() -> Callable[[GripperDesign], list[str]] | None:
    """``FeasibilityRules().check`` when its model can run here (sympy, casadi), else None with a warning."""
    import importlib.util

    missing = [m for m in ("sympy", "casadi") if importlib.util.find_spec(m) is None]
    if missing:
        warnings.warn(
            f"quasi-static pruning is off: the feasibility rules cannot run (no module named {missing[0]!r})",
            stacklevel=3,
        )
        return None
    from ..screening import FeasibilityRules

    return FeasibilityRules().check


def protocol_config(kind: str, protocol: Any) -> dict[str, Any] | None:
    """The simulation protocol scores are made with, as a JSON-safe dict; None for the analytic objective.

    Parameters
    ----------
    kind : str
        :func:`objective_kind` of the objective.
    protocol : planar_sim.protocol.TrialProtocol or mapping, optional
        Default ``TrialProtocol()`` (None when the simulator is not installed).
    """
    if kind == "analytic":
        return None
    if protocol is None:
        try:
            from planar_sim.protocol import TrialProtocol
        except ImportError:  # no simulator here: nothing to record
            return None
        protocol = TrialProtocol()
    d = protocol.to_dict() if hasattr(protocol, "to_dict") else dict(protocol)
    return json_safe(d)


def protocol_hash(protocol: Mapping[str, Any]) -> str:
    """A short (12 hex digits) SHA-256 of a protocol's fields, to tell protocols apart in trial records.

    Parameters
    ----------
    protocol : mapping
        ``TrialProtocol.to_dict()`` (SI values).

    Returns
    -------
    str
    """
    text = json.dumps(json_safe(dict(protocol)), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def _protocol_difference(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[str]:
    """``field old -> new`` for every field where two protocol dicts differ (missing: "absent")."""
    out = []
    for k in [*new, *(k for k in old if k not in new)]:
        a, b = old.get(k, "absent"), new.get(k, "absent")
        if a != b:
            out.append(f"{k} {a!r} -> {b!r}")
    return out


def check_protocol(study_name: str, old_config: Mapping[str, Any], protocol: dict[str, Any] | None) -> None:
    """Refuse (:class:`StudyError`) to join a study scored with another protocol (no record: compatible)."""
    if _PROTOCOL_KEY not in old_config:
        return  # created before protocols were recorded: unknown, treated as compatible
    old = old_config[_PROTOCOL_KEY]
    if old == protocol:
        return
    if old is None or protocol is None:

        def word(d: Any) -> str:
            return "none (no simulator)" if d is None else "recorded"

        diff = [f"protocol {word(old)} -> {word(protocol)}"]
    else:
        diff = _protocol_difference(old, protocol)
    shown = ", ".join(diff[:4]) + (f" (+{len(diff) - 4} more)" if len(diff) > 4 else "")
    raise StudyError(
        f"study {study_name!r} was scored with another simulation protocol: {shown}; scores "
        "would not be comparable (start a new study)"
    )


def check_randomization(study_name: str, old_config: Mapping[str, Any], new: dict[str, Any] | None) -> None:
    """Refuse (:class:`StudyError`) to join a study scored with another randomization (absent: none)."""
    old = old_config.get(_RANDOMIZATION_KEY)
    if old == new:
        return

    def word(d: Any) -> str:
        if d is None:
            return "none"
        from ..scoring import ROBUST_RANDOMIZATION

        return "robust" if d == json_safe(ROBUST_RANDOMIZATION.to_dict()) else json.dumps(d)

    hint = "; resume it with --robust (randomize=True)" if word(old) == "robust" and new is None else ""
    hint = "; resume it with --no-robust (randomize=False)" if old is None else hint
    raise StudyError(
        f"study {study_name!r} was scored with randomization {word(old)}; this run asks "
        f"{word(new)} (scores would not be comparable{hint})"
    )


def _score_fields(res: Any) -> dict[str, Any]:
    """The user attributes of a scored trial from a ``DesignScore``-like result (JSON-safe)."""
    d = res.to_dict() if hasattr(res, "to_dict") else {}
    objs = []
    for o in d.get("objects", getattr(res, "objects", [])):
        o = o.to_dict() if hasattr(o, "to_dict") else dict(o)
        objs.append(
            {
                "object": o.get("object"),
                "mean_lift_height": o.get("mean_lift_height"),
                "heights": o.get("lift_heights", o.get("heights")),
                "outcomes": o.get("outcomes"),
                "seeds": o.get("seeds"),
                "invalid_reasons": o.get("invalid_reasons"),
            }
        )
    out = {
        "score": getattr(res, "score", d.get("score")),
        "mean": getattr(res, "mean", d.get("mean")),
        "minimum": getattr(res, "minimum", d.get("minimum")),
        "valid": bool(getattr(res, "valid", d.get("valid", True))),
        "objects": objs,
    }
    if "score_valid_trials" in d:
        out["score_valid_trials"] = d["score_valid_trials"]
    if "engines" in d:  # a study over several engines: each engine's score and ratio
        out["engine_scores"] = d["engines"]
    return json_safe(out)


#: Stage-1 order of the paper's objects for the pruned objective, cheapest first: mean wall
#: time of one trial over 5 feasible designs sampled from Table I (seed 5), on the 2-core
#: machine of bench/results/study.md: cyl:8 0.089 s, cyl:20 0.105, cyl:80 0.131, box:50x10
#: 0.131, box:150x10 0.138, box:150x30 0.149, box:50x30 0.164 (``bench/bench_study.py``
#: measures it again). Objects not listed keep their order, after these.
OBJECT_COST_ORDER: tuple[str, ...] = (
    "cyl:8",
    "cyl:20",
    "cyl:80",
    "box:50x10",
    "box:150x10",
    "box:150x30",
    "box:50x30",
)
#: Stage-1 order by how well one trial of the object predicts the final score: Spearman rho of
#: trial 0's lift height with the eq. 11 score over the 260 complete designs of the plain
#: 300-trial study of bench/results/study.md: box:50x30 0.77, box:150x10 0.75, box:150x30
#: 0.68, box:50x10 0.56, cyl:80 0.17, cyl:20 0.10, cyl:8 -0.17 (the best designs drop the thin
#: cylinder). After the two cheapest objects (cyl:8, cyl:20) the partial score predicts the
#: final one with rho 0.10; after box:50x30 and box:150x10, 0.6-0.7.
OBJECT_INFO_ORDER: tuple[str, ...] = (
    "box:50x30",
    "box:150x10",
    "box:150x30",
    "box:50x10",
    "cyl:80",
    "cyl:20",
    "cyl:8",
)
#: Stage-1 orders by name.
STAGE_ORDERS: tuple[str, ...] = ("cost", "informative")
#: Pruners of the staged objective by name.
PRUNERS: tuple[str, ...] = ("none", "sha", "hyperband")


def trial_value(trial: Any, config: Mapping[str, Any] | None) -> float | None:
    """A trial's value for ranking: its value, or in a multi-objective study its ``score`` goal
    (the first goal when ``score`` is not one); None when it has none.

    Parameters
    ----------
    trial : optuna.trial.FrozenTrial
    config : mapping, optional
        The study's :data:`CONFIG_ATTR` (its ``objectives``).
    """
    vals = trial.values
    if not vals:
        return None
    objs = list((config or {}).get("objectives") or ["score"])
    i = objs.index("score") if "score" in objs else 0
    return float(vals[i]) if i < len(vals) else None


def stage_order(objects: Sequence[str] | None, order: str = "cost") -> list[int]:
    """Indices of the study's objects in the order stage 1 runs them.

    ``order="cost"``: cheapest first (:data:`OBJECT_COST_ORDER`); ``"informative"``: the objects
    whose single trial best predicts the final score first (:data:`OBJECT_INFO_ORDER`). Objects
    not listed follow, in their order.
    """
    from planar_sim.objects import PAPER_OBJECTS

    if order not in STAGE_ORDERS:
        raise UnknownKeyError("stage order", order, STAGE_ORDERS)
    names = list(objects) if objects is not None else list(PAPER_OBJECTS)
    table = OBJECT_COST_ORDER if order == "cost" else OBJECT_INFO_ORDER
    rank = {n: k for k, n in enumerate(table)}
    return sorted(range(len(names)), key=lambda i: (rank.get(names[i], len(rank)), i))


def pruner_config(pruner: Any, n_steps: int) -> dict[str, Any] | None:
    """The recorded pruner of a staged study (None: no pruner), from a name or a dict.

    ``"sha"``: Optuna's ``SuccessiveHalvingPruner(min_resource=2, reduction_factor=3)``;
    ``"hyperband"``: ``HyperbandPruner(min_resource=1, max_resource=n_steps, reduction_factor=3)``;
    a dict ``{"name": ..., "min_resource": ..., "reduction_factor": ..., "order": ...}`` or the
    text ``"sha:3:2"`` / ``"sha:2:3:informative"`` (name, min_resource, reduction_factor, stage-1
    order, :func:`stage_order`) sets them. A
    resource is one object's first trial (stage 1 has ``n_steps`` = the number of objects).
    """
    if pruner is None or pruner == "none" or pruner is False:
        return None
    if isinstance(pruner, str) and ":" in pruner:  # "sha:MIN_RESOURCE:REDUCTION_FACTOR[:ORDER]"
        parts = pruner.split(":")
        order = parts.pop() if parts[-1] in STAGE_ORDERS else None
        try:
            nums = [int(x) for x in parts[1:]]
        except ValueError:
            raise ArgumentError(
                "pruner", pruner, "NAME:MIN_RESOURCE[:REDUCTION_FACTOR][:ORDER] with integers"
            ) from None
        pruner = dict(zip(("name", "min_resource", "reduction_factor"), [parts[0], *nums], strict=False))
        if order is not None:
            pruner["order"] = order
    if isinstance(pruner, str):
        pruner = {"name": pruner}
    if not isinstance(pruner, Mapping) or pruner.get("name") not in PRUNERS[1:]:
        name = pruner.get("name") if isinstance(pruner, Mapping) else pruner
        raise UnknownKeyError("pruner", name, PRUNERS)
    keys = ("name", "min_resource", "reduction_factor", "order", "n_steps")
    extra = [k for k in pruner if k not in keys]
    if extra:
        raise UnknownKeyError("pruner setting", extra[0], keys[:4])
    name = pruner["name"]
    mr = check_int("pruner min_resource", pruner.get("min_resource", 2 if name == "sha" else 1), 1, n_steps)
    rf = check_int("pruner reduction_factor", pruner.get("reduction_factor", 3), 2)
    out = {"name": name, "min_resource": mr, "reduction_factor": rf, "n_steps": int(n_steps)}
    order = pruner.get("order", "cost")
    if order not in STAGE_ORDERS:
        raise UnknownKeyError("stage order", order, STAGE_ORDERS)
    if order != "cost":  # recorded only when not the default, so older records stay equal
        out["order"] = order
    return out


def make_pruner(config: Mapping[str, Any] | None) -> Any:
    """The Optuna pruner of a recorded :func:`pruner_config` (``NopPruner`` for None)."""
    import optuna

    if config is None:
        return optuna.pruners.NopPruner()
    if config["name"] == "sha":
        return optuna.pruners.SuccessiveHalvingPruner(
            min_resource=config["min_resource"], reduction_factor=config["reduction_factor"]
        )
    return optuna.pruners.HyperbandPruner(
        min_resource=config["min_resource"],
        max_resource=config["n_steps"],
        reduction_factor=config["reduction_factor"],
    )


@dataclass
class TrialObjective:
    """The function each worker hands to ``study.optimize``: budget guard, pruning, evaluation, record.

    Picklable. ``evaluate`` is ``design -> DesignScore``-like, ``rules`` is
    ``design -> list of failed rule names`` (None: no pruning), ``n_trials``
    the study's budget, ``constants`` the non-optimized fields (SI).
    ``search`` (a :class:`~analysis.study.SearchSpace`) and ``base`` (the base
    design) replace ``space`` and ``constants`` when given; ``objectives`` are
    the goals (:mod:`analysis.study._metrics`; two or more: a tuple of values);
    ``pruner`` a recorded :func:`pruner_config` (the simulated score is then made
    in stages, :func:`analysis.scoring.score_design_staged`, objects in
    ``order``, and reported to Optuna after each object of stage 1).
    """

    evaluate: Callable[[GripperDesign], Any]
    rules: Callable[[GripperDesign], list[str]] | None
    n_trials: int
    constants: dict[str, Any]
    space: DesignSpace = DESIGN_SPACE
    host: str = field(default_factory=socket.gethostname)
    #: ``{"dt": s, "hash": ...}`` of the simulation protocol, recorded on every scored trial.
    protocol_info: dict[str, Any] | None = None
    search: Any = None
    base: GripperDesign | None = None
    objectives: tuple[str, ...] = ("score",)
    pruner: dict[str, Any] | None = None
    order: tuple[int, ...] | None = None

    def __call__(self, trial: Any) -> float:
        import optuna

        trial.set_user_attr("worker", {"host": self.host, "pid": os.getpid()})
        # Trials of local processes that are gone are failed first: they must not hold the budget.
        trials = trial.study.get_trials(deepcopy=False)
        if fail_lost_local_trials(trial.study, trials):
            trials = trial.study.get_trials(deepcopy=False)
        # Budget guard: count the budgeted trials numbered before this one.
        before = [t for t in trials if t.number < trial.number]
        if budget_count(before) >= self.n_trials:
            trial.set_user_attr("surplus", True)
            trial.study.stop()
            raise SurplusTrial(f"trial {trial.number} is over the budget of {self.n_trials}")
        if "origin" not in trial.user_attrs:
            trial.set_user_attr("origin", "sampler")
        t0 = time.perf_counter()
        try:
            return self._evaluate(trial, t0)
        except optuna.TrialPruned:
            raise
        except Exception as e:
            trial.set_user_attr(BUDGET_FAIL_ATTR, f"{type(e).__name__}: {e}"[:2000])
            trial.set_user_attr("traceback", traceback.format_exc()[-4000:])
            trial.set_user_attr("wall_time_s", time.perf_counter() - t0)
            raise

    def _evaluate(self, trial: Any, t0: float) -> float | tuple[float, ...]:
        import optuna

        from ._metrics import needs_simulation, statics_value

        if self.search is not None:
            try:
                design = self.search.suggest(trial, self.base)
            except DesignError as e:
                trial.set_user_attr("pruned_reason", "constraint")
                trial.set_user_attr("constraint", str(e))
                trial.set_user_attr("wall_time_s", time.perf_counter() - t0)
                raise optuna.TrialPruned(f"breaks a design rule: {e}") from None
            trial.set_user_attr("design_mm", self.search.design_mm(design))
        else:
            design = suggest_design(trial, self.space, self.constants)
            trial.set_user_attr("design_mm", design_mm(design))
        if self.rules is not None:
            failed = list(self.rules(design))
            if failed:
                trial.set_user_attr("pruned_reason", "infeasible")
                trial.set_user_attr("failed_rules", [str(r) for r in failed])
                trial.set_user_attr("wall_time_s", time.perf_counter() - t0)
                raise optuna.TrialPruned(f"fails quasi-static rules: {', '.join(map(str, failed))}")
        values: dict[str, float] = {}
        if needs_simulation(self.objectives):
            res = self._staged(trial, design, t0) if self.pruner is not None else self.evaluate(design)
            fields_ = _score_fields(res)
            for k, v in fields_.items():
                trial.set_user_attr(k, v)
            trial.set_user_attr("wall_time_s", time.perf_counter() - t0)
            trial.set_user_attr("versions", versions("optuna", "SQLAlchemy"))
            if self.protocol_info is not None:
                trial.set_user_attr("protocol", dict(self.protocol_info))
            if isinstance(self.evaluate, SimulationObjective):
                from planar_sim import jit

                trial.set_user_attr("jit", jit.enabled())
            if not fields_["valid"] or fields_["score"] is None:
                trial.set_user_attr("pruned_reason", "invalid_simulation")
                raise optuna.TrialPruned("the simulation became unphysical in at least one trial")
            values.update(
                {k: float(fields_[k]) for k in ("score", "mean", "minimum") if k in self.objectives}
            )
        for o in self.objectives:
            if o not in values:
                values[o] = statics_value(o, design)
        if self.objectives != ("score",):
            trial.set_user_attr("objective_values", {o: values[o] for o in self.objectives})
            trial.set_user_attr("wall_time_s", time.perf_counter() - t0)
        if len(self.objectives) == 1:
            return float(values[self.objectives[0]])
        return tuple(float(values[o]) for o in self.objectives)

    def _staged(self, trial: Any, design: GripperDesign, t0: float) -> Any:
        """The simulated score in stages, reported to Optuna after each object of stage 1."""
        import optuna

        from ..scoring import score_design_staged

        ev = self.evaluate
        if not isinstance(ev, SimulationObjective):
            raise ArgumentError("pruner", self.pruner["name"], "needs the simulation objective")

        def on_step(k: int, value: float, done: list[dict[str, Any]]) -> None:
            bad = [r for r in done if r["outcome"] == "invalid"]
            if bad:
                trial.set_user_attr("pruned_reason", "invalid_simulation")
                trial.set_user_attr("pruned_at_step", k)
                trial.set_user_attr("stage1", json_safe(done))
                trial.set_user_attr("wall_time_s", time.perf_counter() - t0)
                raise optuna.TrialPruned(f"the simulation of {bad[0]['object']} became unphysical")
            trial.report(value, k)
            if trial.should_prune():
                trial.set_user_attr("pruned_reason", "pruner")
                trial.set_user_attr("pruner", self.pruner["name"])
                trial.set_user_attr("pruned_at_step", k)
                trial.set_user_attr("pruned_value", value)
                trial.set_user_attr("stage1", json_safe(done))
                trial.set_user_attr("wall_time_s", time.perf_counter() - t0)
                raise optuna.TrialPruned(
                    f"{self.pruner['name']} pruner at step {k} (after {done[-1]['object']}): partial "
                    f"eq. 11 {value:.4g} is below the trials kept at that step"
                )

        multi = len(ev.engines) >= 2
        first = ev.engines[0] if multi else ev.engine
        scale = 1.0 / float(ev.reference_scores[0]) if multi else 1.0

        def step(k: int, value: float, done: list[dict[str, Any]]) -> None:
            # Over several engines the pruner sees the first engine's partial score over its
            # reference (the same engine and scale for every trial, so the steps compare).
            on_step(k, value * scale, done)

        res = score_design_staged(
            design,
            objects=ev.objects,
            trials=ev.trials,
            seed=ev.seed,
            protocol=ev.protocol,
            randomize=ev.randomize,
            trial_fn=ev.trial_fn,
            order=self.order,
            on_step=step,
            engine=first,
        )
        if not multi:
            return res
        return ev.ensemble([res, *(ev.score_in(design, e) for e in ev.engines[1:])])
