"""Is a score a property of the design or of the solver? Default settings against a reference.

A design's score is only worth optimizing if it does not change when the
simulation is made more accurate. :func:`solver_convergence` scores the same
designs on the same objects and seeds twice, at the protocol's settings and at
:meth:`planar_sim.protocol.TrialProtocol.reference` (a quarter of the time
step, five times the solver iterations, so a four times stiffer correction per
second), and compares:

- the Spearman rank correlation of the designs' scores (eq. 11): does the
  ranking an optimizer sees survive?
- the share of (design, object) pairs whose mean lift agrees within 15% or
  20 mm (the larger of the two): do the per-object numbers survive?
- the share of trials that end the same way (power, pinch, dropped, ejected,
  invalid).

The project's defaults were chosen so that these reach 0.9, 85% and 85%
(``bench/bench_convergence.py``, ``docs/simulation.md``).
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.stats import spearmanr

from tendon_model.design import GripperDesign

from .design_score import DesignScore
from .scoring import score_design

__all__ = [
    "ConvergenceResult",
    "solver_convergence",
    "lift_agrees",
    "meets",
    "RANK_MIN",
    "LIFT_MIN",
    "OUTCOME_MIN",
]

#: Targets: rank correlation of the design scores, share of agreeing (design, object) mean lifts,
#: share of trials with the same outcome.
RANK_MIN, LIFT_MIN, OUTCOME_MIN = 0.9, 0.85, 0.85
#: A mean lift agrees when within this fraction of the reference ...
LIFT_REL = 0.15
#: ... or within this many metres of it.
LIFT_ABS = 0.020


def meets(value: float, target: float) -> bool:
    """True when ``value`` reaches ``target``, allowing for floating-point round-off (1e-12).

    Spearman's rho over n designs is a multiple of 6 / (n (n^2 - 1)): over 5 designs one
    swap of two neighbours gives exactly 0.9, which SciPy returns as 0.8999999999999998.
    """
    return math.isfinite(value) and value >= target - 1e-12


def lift_agrees(a: float, ref: float) -> bool:
    """True when mean lift ``a`` (m) agrees with the reference ``ref`` (m): within 15% or 20 mm."""
    if not (math.isfinite(a) and math.isfinite(ref)):
        return False
    return abs(a - ref) <= max(LIFT_REL * abs(ref), LIFT_ABS)


@dataclass
class ConvergenceResult:
    """Scores of the same designs at two solver settings, and how well they agree.

    Attributes
    ----------
    labels : list of str
        One label per design (e.g. ``"space 3"``, ``"best 1"``).
    objects : list of str
    trials : int
        Trials per object.
    default : list of DesignScore
    reference : list of DesignScore
    protocol, reference_protocol : dict
        The two protocols (SI).
    wall_time : dict
        Wall time of each setting, s.
    """

    labels: list[str]
    objects: list[str]
    trials: int
    default: list[DesignScore]
    reference: list[DesignScore]
    protocol: dict
    reference_protocol: dict
    wall_time: dict = field(default_factory=dict)

    def scores(self, which: str = "default") -> np.ndarray:
        """Eq. 11 score of each design (NaN where a trial was invalid)."""
        rows = self.default if which == "default" else self.reference
        return np.array([s.score if s.valid else math.nan for s in rows])

    def mean_lifts(self, which: str = "default") -> np.ndarray:
        """Mean lift of each (design, object), m, shape (designs, objects); NaN with an invalid trial."""
        rows = self.default if which == "default" else self.reference
        out = np.full((len(rows), len(self.objects)), math.nan)
        for i, s in enumerate(rows):
            for j, o in enumerate(s.objects):
                h = np.asarray(o.lift_heights, dtype=float)
                out[i, j] = h.mean() if np.all(np.isfinite(h)) else math.nan
        return out

    def outcomes(self, which: str = "default") -> list[str]:
        """Every trial's outcome, designs x objects x trials in order."""
        rows = self.default if which == "default" else self.reference
        return [oc for s in rows for o in s.objects for oc in o.outcomes]

    @property
    def rank_correlation(self) -> float:
        """Spearman rank correlation of the design scores, default vs reference (invalid designs left out)."""
        a, b = self.scores("default"), self.scores("reference")
        ok = np.isfinite(a) & np.isfinite(b)
        if ok.sum() < 3:
            return math.nan
        return float(spearmanr(a[ok], b[ok]).statistic)

    @property
    def lift_agreement(self) -> float:
        """Share of (design, object) pairs whose mean lift agrees (:func:`lift_agrees`)."""
        a, b = self.mean_lifts("default"), self.mean_lifts("reference")
        agree = [lift_agrees(x, y) for x, y in zip(a.ravel(), b.ravel(), strict=True)]
        return float(np.mean(agree)) if agree else math.nan

    @property
    def outcome_agreement(self) -> float:
        """Share of trials that end the same way at both settings."""
        a, b = self.outcomes("default"), self.outcomes("reference")
        return float(np.mean([x == y for x, y in zip(a, b, strict=True)])) if a else math.nan

    def invalid(self, which: str = "default") -> int:
        """Number of invalid trials at one setting."""
        return sum(oc == "invalid" for oc in self.outcomes(which))

    @property
    def passed(self) -> bool:
        """True when all three agreements reach their targets."""
        return (
            meets(self.rank_correlation, RANK_MIN)
            and meets(self.lift_agreement, LIFT_MIN)
            and meets(self.outcome_agreement, OUTCOME_MIN)
        )

    def per_object_agreement(self) -> dict[str, tuple[float, float]]:
        """Per object: (share of designs whose mean lift agrees, share of trials with the same outcome)."""
        a, b = self.mean_lifts("default"), self.mean_lifts("reference")
        out = {}
        n = self.trials
        oa, ob = self.outcomes("default"), self.outcomes("reference")
        for j, name in enumerate(self.objects):
            lifts = float(np.mean([lift_agrees(x, y) for x, y in zip(a[:, j], b[:, j], strict=True)]))
            same = [
                oa[(i * len(self.objects) + j) * n + t] == ob[(i * len(self.objects) + j) * n + t]
                for i in range(len(self.labels))
                for t in range(n)
            ]
            out[name] = (lifts, float(np.mean(same)))
        return out

    def summary(self) -> dict[str, Any]:
        """The three agreements, the targets and the invalid counts, JSON-ready."""
        return {
            "designs": len(self.labels),
            "objects": list(self.objects),
            "trials_per_object": self.trials,
            "rank_correlation": self.rank_correlation,
            "lift_agreement": self.lift_agreement,
            "outcome_agreement": self.outcome_agreement,
            "targets": {
                "rank_correlation": RANK_MIN,
                "lift_agreement": LIFT_MIN,
                "outcome_agreement": OUTCOME_MIN,
            },
            "passed": self.passed,
            "invalid_default": self.invalid("default"),
            "invalid_reference": self.invalid("reference"),
            "wall_time_s": dict(self.wall_time),
        }


def solver_convergence(
    designs: Sequence[GripperDesign],
    objects: Sequence[str] | None = None,
    trials: int = 4,
    seed: int = 0,
    protocol: Any = None,
    reference: Any = None,
    labels: Sequence[str] | None = None,
    executor: cf.Executor | None = None,
    progress: bool = False,
    reference_seed: int | None = None,
) -> ConvergenceResult:
    """Score every design at the protocol's settings and at the reference settings.

    Parameters
    ----------
    designs : sequence of GripperDesign
    objects : sequence of str, optional
        Default: the paper's seven.
    trials : int
        Trials per object (seeds as in :func:`analysis.scoring.score_design`, the same at both settings).
    seed : int
        Base seed.
    protocol : planar_sim.protocol.TrialProtocol, optional
        Default ``TrialProtocol()``.
    reference : planar_sim.protocol.TrialProtocol, optional
        Default ``protocol.reference()``.
    labels : sequence of str, optional
        Names of the designs in the table.
    executor : concurrent.futures.Executor, optional
        Where the trials run (e.g. a process pool); default this process.
    progress : bool
        Print one line per design and setting on stderr.
    reference_seed : int, optional
        Base seed of the reference run (default ``seed``). With ``reference=protocol``
        and another seed, the result measures the noise floor: how much the same
        settings disagree with themselves over other disturbance draws.

    Returns
    -------
    ConvergenceResult
    """
    from planar_sim.objects import PAPER_OBJECTS
    from planar_sim.protocol import TrialProtocol

    P = protocol if protocol is not None else TrialProtocol()
    R = reference if reference is not None else P.reference()
    objs = list(objects) if objects is not None else list(PAPER_OBJECTS)
    labels = list(labels) if labels is not None else [f"design {i}" for i in range(len(designs))]
    runs: dict[str, list[DesignScore]] = {}
    wall: dict[str, float] = {}
    seeds = {"default": seed, "reference": seed if reference_seed is None else reference_seed}
    for name, prot in (("default", P), ("reference", R)):
        t0 = time.perf_counter()
        rows = []
        for i, d in enumerate(designs):
            rows.append(
                score_design(d, objs, trials=trials, seed=seeds[name], protocol=prot, executor=executor)
            )
            if progress:
                import sys

                print(f"  {name}: {i + 1}/{len(designs)} designs", file=sys.stderr, flush=True)
        runs[name] = rows
        wall[name] = time.perf_counter() - t0
    return ConvergenceResult(
        labels=labels,
        objects=[str(o) for o in objs],
        trials=int(trials),
        default=runs["default"],
        reference=runs["reference"],
        protocol=P.to_dict(),
        reference_protocol=R.to_dict(),
        wall_time=wall,
    )
