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

Where the pieces live (all re-exported here): :class:`SimulationObjective` in
``_simulation``; the protocol and randomization record in ``_protocol``; the
staged objective's object order and pruner in ``_stages``; the function a
worker runs per trial (:class:`TrialObjective`) and :func:`trial_value` in
``_trial``.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tendon_model.design import DESIGN_SPACE, GripperDesign
from tendon_model.errors import ArgumentError, UnknownKeyError

from .._util import check_float, check_int
from ..design_score import combine_scores
from ._protocol import check_protocol, check_randomization, protocol_config, protocol_hash
from ._simulation import SimulationObjective
from ._stages import (
    OBJECT_COST_ORDER,
    OBJECT_INFO_ORDER,
    PRUNERS,
    STAGE_ORDERS,
    make_pruner,
    pruner_config,
    stage_order,
)
from ._trial import TrialObjective, trial_value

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
