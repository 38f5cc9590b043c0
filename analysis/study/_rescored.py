"""The records of a re-scoring: its settings, the re-scored designs, and their merge into a study record.

:class:`RescoreSettings` says how a study's designs are re-scored (and keys
the cache), :class:`RescoredDesign` and :class:`RescoreResult` hold what
:func:`analysis.study.rescore_study` found, and :func:`merge_rescore` puts it
into a ``StudyRecord.to_dict()``. Scores are dimensionless (eq. 11), lift
heights m, designs in the mm convention.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from ._protocol import protocol_hash

__all__ = ["RescoreSettings", "RescoredDesign", "RescoreResult", "merge_rescore"]


#: Outcome names counted per object, in order.
_OUTCOMES: tuple[str, ...] = ("power", "pinch", "dropped", "ejected", "invalid")


def _finite(v: Any) -> float | None:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


@dataclass(frozen=True)
class RescoreSettings:
    """How the designs of a study are re-scored.

    Attributes
    ----------
    protocol : dict
        The reference protocol, every field (SI): ``TrialProtocol.from_dict(recorded).reference()``.
    objects : list of str or None
        The study's objects (``None``: the paper's seven).
    trials : int
        Trials per object.
    seed : int
        Base scoring seed.
    randomization : dict or None
        The study's randomization ranges (``Randomization.to_dict()``), or None.
    constants_mm : dict
        The study's non-optimized design fields (mm convention).
    trial_fn : str or None
        Qualified name of a replacement trial function (tests), else None.
    note : str or None
        How the protocol was found (e.g. not recorded, defaults assumed).
    engines : list of str or None
        Two or more engines: each design (and the paper design) is scored in every engine at
        that engine's reference settings (:func:`engine_reference`), and its reference value is
        the smallest of its score over the paper design's in that engine. None: Pymunk alone.
    """

    protocol: dict[str, Any]
    objects: list[str] | None
    trials: int
    seed: int
    randomization: dict[str, Any] | None
    constants_mm: dict[str, Any] = field(default_factory=dict)
    trial_fn: str | None = None
    note: str | None = None
    engines: list[str] | None = None

    def key_dict(self) -> dict[str, Any]:
        """The settings that enter the cache digest (``engines`` only when set, so old caches hold)."""
        d = {k: v for k, v in dataclasses.asdict(self).items() if k != "note"}
        if d.get("engines") is None:
            d.pop("engines", None)
        return d

    def digest(self) -> str:
        """SHA-256 (first 16 hex digits) of :meth:`key_dict` as canonical JSON."""
        text = json.dumps(self.key_dict(), sort_keys=True, separators=(",", ":"), default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def to_dict(self) -> dict[str, Any]:
        """JSON-able summary: dt (s), iterations, protocol hash, objects, trials, seed, randomization."""
        return {
            "dt": self.protocol.get("dt"),
            "iterations": self.protocol.get("iterations"),
            "protocol_hash": protocol_hash(self.protocol),
            "objects": self.objects,
            "trials_per_object": self.trials,
            "seed": self.seed,
            "randomization": self.randomization,
            "digest": self.digest(),
            "note": self.note,
            **({"engines": list(self.engines)} if self.engines else {}),
        }


@dataclass
class RescoredDesign:
    """One re-scored design.

    Attributes
    ----------
    rank : int
        Its rank by the study's (default-settings) value, from 1.
    number : int
        Trial number.
    value : float
        The study's value of the trial (eq. 11 at the study's settings), dimensionless.
    design_mm : dict
        The design's 8 parameters, mm convention.
    reference : dict
        The reference score: ``score`` (1), ``mean`` and ``minimum`` (m),
        ``valid``, ``n_invalid``, ``objects`` (per object: ``object``,
        ``mean_lift_height`` m, ``lift_heights`` m, ``outcomes``), ``wall_time_s``.
    cached : bool
        Read from the study's cache rather than computed now.
    """

    rank: int
    number: int
    value: float
    design_mm: dict[str, float]
    reference: dict[str, Any]
    cached: bool = False

    @property
    def reference_score(self) -> float | None:
        """Eq. 11 at reference settings (None when a reference trial was invalid)."""
        return _finite(self.reference.get("score"))

    @property
    def reference_minimum(self) -> float | None:
        """The worst object's mean lift height at reference settings, m (None when invalid)."""
        return _finite(self.reference.get("minimum"))

    @property
    def ratio(self) -> float | None:
        """Reference score / default-settings score (None when either is missing or 0)."""
        r, v = self.reference_score, _finite(self.value)
        return None if r is None or not v else r / v

    def outcome_counts(self) -> dict[str, dict[str, int]]:
        """Per object, how many reference trials ended power, pinch, dropped, ejected, invalid."""
        out = {}
        for o in self.reference.get("objects", []):
            counts = dict.fromkeys(_OUTCOMES, 0)
            for x in o.get("outcomes", []):
                counts[x] = counts.get(x, 0) + 1
            out[str(o["object"])] = counts
        return out

    def mean_heights(self) -> dict[str, float | None]:
        """Per object, the mean lift height at reference settings, m (None when invalid)."""
        return {
            str(o["object"]): _finite(o.get("mean_lift_height")) for o in self.reference.get("objects", [])
        }

    def to_row(self, robust_value: float | None) -> dict[str, Any]:
        """One row of the re-scoring table (JSON-able)."""
        return {
            "rank": self.rank,
            "trial": self.number,
            "default_score": _finite(self.value),
            "reference_score": self.reference_score,
            "ratio": self.ratio,
            "reference_mean_m": _finite(self.reference.get("mean")),
            "reference_minimum_m": self.reference_minimum,
            "robust_value": robust_value,
            "valid": bool(self.reference.get("valid", False)),
            "n_invalid": int(self.reference.get("n_invalid", 0)),
            "cached": self.cached,
            "design_mm": self.design_mm,
            "objects": [
                {"object": k, "mean_lift_height_m": h, "outcomes": self.outcome_counts()[k]}
                for k, h in self.mean_heights().items()
            ],
            **({"engines": self.reference["engines"]} if "engines" in self.reference else {}),
        }


@dataclass
class RescoreResult:
    """The re-scored designs of a study.

    Attributes
    ----------
    study_name : str
        The study.
    settings : RescoreSettings or None
        How they were re-scored (None when nothing could be re-scored).
    designs : list of RescoredDesign
        In rank order (by the study's value).
    note : str or None
        Why nothing was re-scored, or how the protocol was found.
    wall_time_s : float
        Time spent scoring in this call, s (0 when everything came from the cache).
    """

    study_name: str
    settings: RescoreSettings | None
    designs: list[RescoredDesign]
    note: str | None = None
    wall_time_s: float = 0.0

    @property
    def robust_statistic(self) -> str:
        """``"score"`` (randomized reference score) or ``"minimum"`` (worst object's reference mean, m)."""
        return "score" if self.settings is not None and self.settings.randomization else "minimum"

    def robust_value(self, d: RescoredDesign) -> float | None:
        """The robust statistic of one re-scored design (see the module notes)."""
        return d.reference_score if self.robust_statistic == "score" else d.reference_minimum

    @property
    def best(self) -> RescoredDesign | None:
        """The highest reference score (the better rank among ties), or None."""
        ok = [d for d in self.designs if d.reference_score is not None]
        return max(ok, key=lambda d: (d.reference_score, -d.rank)) if ok else None

    @property
    def robust_best(self) -> RescoredDesign | None:
        """The highest robust statistic, ties by reference score then rank, or None."""
        ok = [d for d in self.designs if self.robust_value(d) is not None and d.reference_score is not None]
        return max(ok, key=lambda d: (self.robust_value(d), d.reference_score, -d.rank)) if ok else None

    @property
    def n_cached(self) -> int:
        """Designs read from the cache."""
        return sum(d.cached for d in self.designs)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict: settings, table, best and robust best with their per-object outcomes."""
        best, rb = self.best, self.robust_best

        def pick(d: RescoredDesign | None, value: float | None) -> dict[str, Any] | None:
            if d is None:
                return None
            return {"trial": d.number, "rank": d.rank, "value": value, "design_mm": d.design_mm}

        stat = (
            "reference score (eq. 11) under the study's randomization, 1"
            if self.robust_statistic == "score"
            else "minimum over objects of the reference mean lift height, m"
        )
        return {
            "status": "done" if self.designs else "skipped",
            "note": self.note,
            "settings": None if self.settings is None else self.settings.to_dict(),
            "n_designs": len(self.designs),
            "n_cached": self.n_cached,
            "wall_time_s": self.wall_time_s,
            "robust_statistic": {"name": self.robust_statistic, "description": stat},
            "table": [d.to_row(self.robust_value(d)) for d in self.designs],
            "best": pick(best, None if best is None else best.reference_score),
            "robust_best": pick(rb, None if rb is None else self.robust_value(rb)),
            "best_outcomes": None if best is None else best.outcome_counts(),
            "robust_best_outcomes": None if rb is None else rb.outcome_counts(),
            "best_objects_mean_lift_height_m": None if best is None else best.mean_heights(),
            "robust_best_objects_mean_lift_height_m": None if rb is None else rb.mean_heights(),
            "units": {
                "default_score": "1 (eq. 11 at the study's settings)",
                "reference_score": "1 (eq. 11 at reference settings)",
                "ratio": "reference_score / default_score",
                "lift heights": "m",
                "design_mm": "mm convention: lengths mm, k_s N/mm, T_pt N",
            },
        }


def merge_rescore(record: Mapping[str, Any], result: RescoreResult | None, note: str | None = None) -> dict:
    """A study record dict (``StudyRecord.to_dict()``) with the re-scoring merged in.

    Parameters
    ----------
    record : mapping
        ``StudyRecord.to_dict()``.
    result : RescoreResult or None
        The re-scoring, or None when it was skipped.
    note : str, optional
        Why it was skipped (e.g. ``--no-rescore``) when ``result`` is None.

    Returns
    -------
    dict
        ``record`` plus: ``best_params_default_settings``,
        ``best_value_default_settings``, ``best_trial_default_settings`` and
        ``best_objects_mean_lift_height_m_default_settings`` (the study's own
        best by its value); ``best_params``, ``best_trial``, ``best_value`` and
        ``best_objects_mean_lift_height_m`` of the best re-scored design at
        reference settings (the default-settings best when nothing was
        re-scored; ``best_params_source`` says which: ``"reference"`` or
        ``"default_settings"``); ``robust_best_params`` and
        ``robust_best_trial`` (None without re-scoring); and ``rescore``
        (:meth:`RescoreResult.to_dict`, or ``{"status": "skipped", "note": ...}``).
    """
    d = dict(record)
    for k in ("best_params", "best_value", "best_trial", "best_objects_mean_lift_height_m"):
        d[f"{k}_default_settings"] = record.get(k)
    units = dict(d.get("units") or {})
    units["best_value_default_settings"] = "1 (eq. 11 at the study's settings)"
    d["best_params_source"] = "default_settings"
    d["robust_best_params"] = None
    d["robust_best_trial"] = None
    if result is None or not result.designs or result.best is None:
        why = (
            note if result is None else (result.note or "no re-scored design was valid at reference settings")
        )
        d["rescore"] = result.to_dict() if result is not None else {"status": "skipped", "note": why}
        d["rescore"]["note"] = why
        d["units"] = units
        return d
    rd = result.to_dict()
    best, rb = result.best, result.robust_best
    d.update(
        {
            "best_params": best.design_mm,
            "best_trial": best.number,
            "best_value": best.reference_score,
            "best_objects_mean_lift_height_m": best.mean_heights(),
            "best_params_source": "reference",
            "robust_best_params": None if rb is None else rb.design_mm,
            "robust_best_trial": None if rb is None else rb.number,
            "rescore": rd,
        }
    )
    s = result.settings
    units["best_value"] = f"1 (eq. 11 at reference settings, {s.trials} trials per object)"
    units["robust_best_params"] = "mm convention; chosen by " + rd["robust_statistic"]["description"]
    d["units"] = units
    return d
