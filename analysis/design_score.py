"""A design's score: the per-object lift heights and how they combine (the paper's eq. 11).

:class:`ObjectScore` holds one object's trials (lift heights in m, outcomes,
seeds), :class:`DesignScore` a design's objects and the three combinations of
their mean heights (:func:`combine_scores`: eq. 11 ``prod_i (1 + mean h_i)``,
dimensionless; their mean and minimum, m). :mod:`analysis.scoring` makes them
(and re-exports these names); invalid trials make a design ``valid=False``
with NaN scores, and what the valid trials alone give is kept apart.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tendon_model.design import GripperDesign
from tendon_model.errors import ArgumentError, UnknownKeyError
from tendon_model.io import atomic_write_text

from ._util import json_safe

__all__ = ["SCORE_KINDS", "ObjectScore", "DesignScore", "combine_scores"]


#: The three ways of combining per-object mean lift heights.
SCORE_KINDS: tuple[str, ...] = ("score", "mean", "minimum")


@dataclass
class ObjectScore:
    """Trials of one object.

    Attributes
    ----------
    object : str
        Object spec (``box:WxT``, ``cyl:D``, ... in mm).
    lift_heights : list of float
        Lift height of each trial, m (NaN for an invalid trial).
    outcomes : list of str
        How each trial ended: power, pinch, ejected, dropped or invalid.
    invalid_reasons : list of str or None
        Why a trial was invalid (None for valid trials).
    seeds : list of int
        Simulation seed of each trial.
    randomized : list of dict
        The randomized quantities drawn for each trial (empty dicts without randomization).
    """

    object: str
    lift_heights: list[float]
    outcomes: list[str]
    invalid_reasons: list[str | None]
    seeds: list[int]
    randomized: list[dict[str, float]] = field(default_factory=list)

    @property
    def n_invalid(self) -> int:
        """Number of invalid trials."""
        return sum(o == "invalid" for o in self.outcomes)

    @property
    def mean_lift_height(self) -> float:
        """Mean lift height over the trials, m; NaN when any trial is invalid."""
        if self.n_invalid:
            return math.nan
        return float(np.mean(self.lift_heights))

    @property
    def mean_valid_lift_height(self) -> float:
        """Mean lift height over the valid trials only, m (0 when none is valid)."""
        h = [v for v, o in zip(self.lift_heights, self.outcomes, strict=True) if o != "invalid"]
        return float(np.mean(h)) if h else 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict (heights in m)."""
        return {
            "object": self.object,
            "mean_lift_height": json_safe(self.mean_lift_height),
            "lift_heights": [json_safe(h) for h in self.lift_heights],
            "outcomes": list(self.outcomes),
            "invalid_reasons": list(self.invalid_reasons),
            "seeds": list(self.seeds),
            "randomized": list(self.randomized),
        }


def combine_scores(mean_heights: Sequence[float]) -> dict[str, float]:
    """The three scores from per-object mean lift heights (m).

    Returns ``{"score": prod(1 + h_i), "mean": mean(h_i), "minimum": min(h_i)}``
    (``score`` dimensionless, the others in m). NaN in, NaN out.
    """
    h = np.asarray(mean_heights, dtype=float)
    if h.size == 0:
        raise ArgumentError("objects", 0, "must hold at least one object")
    return {"score": float(np.prod(1.0 + h)), "mean": float(np.mean(h)), "minimum": float(np.min(h))}


@dataclass
class DesignScore:
    """The score of one design over an object set, with everything that produced it.

    Attributes
    ----------
    design : GripperDesign
        The design scored.
    objects : list of ObjectScore
        Per-object trials, in the order given.
    trials : int
        Trials per object.
    seed : int
        Base seed.
    protocol : dict or None
        The trial protocol's fields.
    randomization : dict or None
        The domain randomization ranges, if any.
    versions : dict
        Versions of crawlergrip and its main dependencies.
    wall_time : float
        Wall-clock time of the scoring, s.
    """

    design: GripperDesign
    objects: list[ObjectScore]
    trials: int
    seed: int
    protocol: dict[str, Any] | None = None
    randomization: dict[str, Any] | None = None
    versions: dict[str, str] = field(default_factory=dict)
    wall_time: float = math.nan
    engine: str = "pymunk"
    engine_settings: dict[str, Any] = field(default_factory=dict)

    @property
    def n_invalid(self) -> int:
        """Number of invalid trials over all objects."""
        return sum(o.n_invalid for o in self.objects)

    @property
    def valid(self) -> bool:
        """False when any trial was invalid; the scores are then NaN."""
        return self.n_invalid == 0

    def _combined(self) -> dict[str, float]:
        return combine_scores([o.mean_lift_height for o in self.objects])

    @property
    def score(self) -> float:
        """The paper's eq. 11, ``prod_i (1 + mean_j h_ij)``, dimensionless (NaN if not valid)."""
        return self._combined()["score"]

    @property
    def mean(self) -> float:
        """Mean lift height over objects and trials, m (NaN if not valid)."""
        return self._combined()["mean"]

    @property
    def minimum(self) -> float:
        """Smallest per-object mean lift height, m (NaN if not valid)."""
        return self._combined()["minimum"]

    @property
    def score_valid_trials(self) -> dict[str, float]:
        """The three scores from the valid trials alone (an object with none counts 0 m)."""
        return combine_scores([o.mean_valid_lift_height for o in self.objects])

    def value(self, kind: str = "score") -> float:
        """One of :data:`SCORE_KINDS` by name."""
        if kind not in SCORE_KINDS:
            raise UnknownKeyError("score kind", kind, SCORE_KINDS)
        return self._combined()[kind]

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict: scores, per-object trials, design (SI), seed, protocol, versions."""
        c = self._combined()
        return {
            "score": json_safe(c["score"]),
            "mean": json_safe(c["mean"]),
            "minimum": json_safe(c["minimum"]),
            "valid": self.valid,
            "n_invalid": self.n_invalid,
            "score_valid_trials": self.score_valid_trials,
            "units": {"score": "1", "mean": "m", "minimum": "m", "lift_heights": "m"},
            "objects": [o.to_dict() for o in self.objects],
            "trials": self.trials,
            "seed": self.seed,
            "design": self.design.to_dict(),
            "protocol": self.protocol,
            "randomization": self.randomization,
            "versions": self.versions,
            "wall_time_s": json_safe(self.wall_time),
            "engine": self.engine,
            "engine_settings": self.engine_settings,
        }

    def to_json(self, path: str | Path | None = None, indent: int = 2) -> str:
        """JSON text of :meth:`to_dict`; also written to ``path`` when given (atomically)."""
        text = json.dumps(self.to_dict(), indent=indent, default=str)
        if path is not None:
            atomic_write_text(path, text + "\n")
        return text

    def to_dataframe(self):
        """One row per trial: object, trial, lift_height (m), outcome, invalid_reason, seed."""
        import pandas as pd

        rows = []
        for o in self.objects:
            cols = zip(o.lift_heights, o.outcomes, o.invalid_reasons, o.seeds, strict=True)
            for j, (h, out, why, s) in enumerate(cols):
                rows.append(
                    {
                        "object": o.object,
                        "trial": j,
                        "lift_height": h,
                        "outcome": out,
                        "invalid_reason": why,
                        "seed": s,
                    }
                )
        return pd.DataFrame(rows)

    def plot(self, ax=None):
        """Bar chart of per-object lift heights (mm) with the trials as dots; returns the Axes."""
        from .plotting import plot_design_score

        return plot_design_score(self, ax=ax)
