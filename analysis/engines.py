"""Do two engines agree on a set of designs? Ranks, per-object lifts and outcomes, with noise floors.

:func:`engine_agreement` scores every design in each engine at its own default settings
(the same objects, trials and seeds, so the same disturbance draws) and, for each engine,
once more with another base seed: how far an engine agrees with itself over other draws is
the most two engines can be expected to agree. :class:`EngineComparison` holds the scores
and computes the measures of ``bench/bench_engines.py`` (targets of issue 23: design
scores rank correlation >= 0.85, every box >= 0.7, outcomes >= 85%).
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tendon_model.design import GripperDesign

from .design_score import DesignScore
from .scoring import score_design

__all__ = [
    "EngineComparison",
    "EnsembleScore",
    "engine_agreement",
    "spearman",
    "RANK_TARGET",
    "BOX_TARGET",
    "OUTCOME_TARGET",
]

#: Targets: rank correlation of design scores, of every box's mean lifts, share of equal outcomes.
RANK_TARGET = 0.85
BOX_TARGET = 0.7
OUTCOME_TARGET = 0.85


def spearman(a: Sequence[float], b: Sequence[float]) -> float:
    """Spearman rank correlation of two sequences (ties get mean ranks); NaN when either is constant.

    Pairs with a non-finite value on either side are left out.
    """
    from scipy.stats import spearmanr

    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size < 3 or np.all(x == x[0]) or np.all(y == y[0]):
        return math.nan
    return float(spearmanr(x, y).statistic)


@dataclass
class EngineComparison:
    """Scores of the same designs in two engines (and each engine again with other seeds).

    Attributes
    ----------
    engines : tuple of str
        The two engines' names.
    labels : list of str
        A name per design.
    objects : list of str
    runs : dict
        ``runs[engine]`` the designs' :class:`DesignScore` at the base seed; ``runs[engine + "@noise"]``
        at the noise seed (when measured).
    wall_time : dict
        Seconds per run.
    """

    engines: tuple[str, str]
    labels: list[str]
    objects: list[str]
    runs: dict[str, list[DesignScore]] = field(default_factory=dict)
    wall_time: dict[str, float] = field(default_factory=dict)

    def scores(self, run: str) -> list[float]:
        """Eq. 11 of every design in one run (NaN for a design with invalid trials)."""
        return [s.score for s in self.runs[run]]

    def mean_lifts(self, run: str, i_obj: int) -> list[float]:
        """Mean lift of object ``i_obj`` for every design in one run, m."""
        return [s.objects[i_obj].mean_lift_height for s in self.runs[run]]

    def outcomes(self, run: str, i_obj: int | None = None) -> list[str]:
        """Every trial's outcome in one run (one object's, or all), in design, object, seed order."""
        out = []
        for s in self.runs[run]:
            for j, o in enumerate(s.objects):
                if i_obj is None or j == i_obj:
                    out += list(o.outcomes)
        return out

    def _pair(self, a: str, b: str) -> dict[str, Any]:
        oa, ob = self.outcomes(a), self.outcomes(b)
        per = {}
        for j, name in enumerate(self.objects):
            xa, xb = self.outcomes(a, j), self.outcomes(b, j)
            per[name] = {
                "rank": spearman(self.mean_lifts(a, j), self.mean_lifts(b, j)),
                "outcomes": float(np.mean([p == q for p, q in zip(xa, xb, strict=True)])),
                f"mean_{a}": float(np.nanmean(self.mean_lifts(a, j))),
                f"mean_{b}": float(np.nanmean(self.mean_lifts(b, j))),
            }
        return {
            "rank": spearman(self.scores(a), self.scores(b)),
            "outcomes": float(np.mean([p == q for p, q in zip(oa, ob, strict=True)])),
            "per_object": per,
        }

    def summary(self) -> dict[str, Any]:
        """The measures: between the engines, and each engine against itself (the noise floors).

        Returns
        -------
        dict
            ``{"between": {...}, "noise": {engine: {...}}, "targets": {...}, "met": {...}}``;
            each ``{...}`` has ``rank`` (design scores), ``outcomes`` (share of equal trial
            outcomes) and ``per_object`` (``rank`` of the mean lifts, ``outcomes``, the mean lifts).
        """
        a, b = self.engines
        between = self._pair(a, b)
        noise = {e: self._pair(e, e + "@noise") for e in self.engines if e + "@noise" in self.runs}
        boxes = {k: v["rank"] for k, v in between["per_object"].items() if k.startswith("box")}
        met = {
            "rank": between["rank"] >= RANK_TARGET,
            "boxes": all(v >= BOX_TARGET for v in boxes.values()),
            "outcomes": between["outcomes"] >= OUTCOME_TARGET,
        }
        return {
            "between": between,
            "noise": noise,
            "targets": {"rank": RANK_TARGET, "boxes": BOX_TARGET, "outcomes": OUTCOME_TARGET},
            "met": met,
        }


def engine_agreement(
    designs: Sequence[GripperDesign],
    objects: Sequence[str] | None = None,
    trials: int = 4,
    seed: int = 0,
    engines: tuple[Any, Any] = ("pymunk", "mujoco"),
    labels: Sequence[str] | None = None,
    executor: cf.Executor | None = None,
    noise_seed: int | None = None,
    protocol: Any = None,
    progress: bool = False,
) -> EngineComparison:
    """Score every design in both engines (and again with ``noise_seed``) on the same trials.

    Parameters
    ----------
    designs : sequence of GripperDesign
    objects : sequence of str, optional
        Default the paper's seven.
    trials : int
        Trials per object (seeds of :func:`analysis.scoring.score_design`).
    seed : int
        Base seed (the same in both engines: the same disturbance draws).
    engines : pair of str or EngineSettings
        The two engines, each at its own default settings unless settings are given.
    labels : sequence of str, optional
    executor : concurrent.futures.Executor, optional
        Where the trials run.
    noise_seed : int, optional
        Also score every design in each engine at this base seed (the noise floors).
    protocol : planar_sim.protocol.TrialProtocol, optional
        The trial protocol (default ``TrialProtocol()``).
    progress : bool
        One line per run on stderr.

    Returns
    -------
    EngineComparison
    """
    from planar_sim.engine import engine_settings
    from planar_sim.objects import PAPER_OBJECTS

    objs = list(objects) if objects is not None else list(PAPER_OBJECTS)
    settings = [engine_settings(e) for e in engines]
    names = tuple(s.name for s in settings)
    out = EngineComparison(
        engines=(names[0], names[1]),
        labels=list(labels) if labels is not None else [f"design {i}" for i in range(len(designs))],
        objects=[str(o) for o in objs],
    )
    plan = [(n, s, seed) for n, s in zip(names, settings, strict=True)]
    if noise_seed is not None:
        plan += [(n + "@noise", s, noise_seed) for n, s in zip(names, settings, strict=True)]
    for run, s, sd in plan:
        t0 = time.perf_counter()
        out.runs[run] = [
            score_design(d, objs, trials=trials, seed=sd, protocol=protocol, executor=executor, engine=s)
            for d in designs
        ]
        out.wall_time[run] = time.perf_counter() - t0
        if progress:
            import sys

            print(
                f"  {run}: {len(designs)} designs in {out.wall_time[run]:.0f} s", file=sys.stderr, flush=True
            )
    return out


@dataclass
class EnsembleScore:
    """One design scored in several engines, and the value a two-engine study maximises.

    The value is the smallest over the engines of the design's score divided by the reference
    design's score in that engine (normally the paper's design at the same settings and seeds):
    a design is as good as its worst verdict, and each engine is measured in its own units, so
    that neither engine's scale dominates. ``score`` is that value (NaN when any trial of any
    engine was invalid); ``mean`` and ``minimum`` are the smallest of the engines' (m).

    Attributes
    ----------
    engines : tuple of str
    runs : list of DesignScore
        One per engine, in the order of ``engines``.
    references : tuple of float
        The reference score in each engine (eq. 11, dimensionless, > 0).
    """

    engines: tuple[str, ...]
    runs: list[DesignScore]
    references: tuple[float, ...]

    @property
    def valid(self) -> bool:
        """False when any trial in any engine was invalid."""
        return all(r.valid for r in self.runs)

    @property
    def n_invalid(self) -> int:
        return sum(r.n_invalid for r in self.runs)

    @property
    def ratios(self) -> dict[str, float]:
        """Each engine's score over its reference score (dimensionless; NaN when invalid)."""
        return {e: r.score / ref for e, r, ref in zip(self.engines, self.runs, self.references, strict=True)}

    @property
    def score(self) -> float:
        """The smallest ratio over the engines (see the class docstring)."""
        vals = list(self.ratios.values())
        return math.nan if any(v != v for v in vals) else min(vals)

    @property
    def mean(self) -> float:
        return min(r.mean for r in self.runs)

    @property
    def minimum(self) -> float:
        return min(r.minimum for r in self.runs)

    @property
    def engine_scores(self) -> dict[str, float]:
        """Eq. 11 in each engine (dimensionless; NaN when invalid)."""
        return {e: r.score for e, r in zip(self.engines, self.runs, strict=True)}

    @property
    def objects(self) -> list[Any]:
        """Per object, the worse engine's trials (the lower mean lift), for records and plots."""
        out = []
        for per in zip(*(r.objects for r in self.runs), strict=True):
            out.append(
                min(per, key=lambda o: o.mean_lift_height if o.mean_lift_height == o.mean_lift_height else -1)
            )
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-able: the value, per-engine scores and ratios, the worse engine's objects."""
        from ._util import json_safe

        return json_safe(
            {
                "score": self.score,
                "mean": self.mean,
                "minimum": self.minimum,
                "valid": self.valid,
                "n_invalid": self.n_invalid,
                "objects": [o.to_dict() for o in self.objects],
                "engines": {
                    e: {
                        "score": r.score,
                        "reference": ref,
                        "ratio": r.score / ref,
                        "engine_settings": r.engine_settings,
                    }
                    for e, r, ref in zip(self.engines, self.runs, self.references, strict=True)
                },
            }
        )
