"""The goals a study can maximize: simulated scores and quasi-static metrics, by name.

``optimize(objectives=...)`` (``crawlergrip optimize --objectives a,b``) takes
one or more names; with two or more the study is multi-objective (Optuna's
Pareto front; every goal is maximized):

- ``score`` (1): the paper's eq. 11 over the simulated trials (the default, alone);
- ``mean``, ``minimum`` (m): the mean and the smallest per-object mean lift height;
- ``precision_band`` (N): the tension band of a parallel pinch of the 20 mm cylinder
  with the slider at rest, :func:`tendon_model.statics.precision_band`;
  ``precision_band@W`` for an object ``W`` mm wide (e.g. ``precision_band@50``);
- any column of :data:`tendon_model.statics.METRICS` with a unit other than ``bool``
  (e.g. ``grasp_force_min``, N), from :func:`tendon_model.statics.design_metrics`.

A study without a simulated goal never runs the simulator (a quasi-static study
takes milliseconds per design).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from tendon_model.design import GripperDesign
from tendon_model.errors import ArgumentError, UnknownKeyError

__all__ = [
    "SIMULATED_OBJECTIVES",
    "parse_objectives",
    "objective_unit",
    "needs_simulation",
    "statics_value",
    "objective_names",
]

#: Simulated goals: name -> (unit, description).
SIMULATED_OBJECTIVES: dict[str, tuple[str, str]] = {
    "score": ("1", "eq. 11, prod_i (1 + mean_j h_ij) over the simulated trials"),
    "mean": ("m", "mean over objects of the mean lift height"),
    "minimum": ("m", "smallest per-object mean lift height"),
}
_BAND = "precision_band"
#: Widths of precision_band@W, mm (a pinch between the DP faces).
_BAND_WIDTH_MM = (1.0, 300.0)


def _statics_metrics() -> dict[str, tuple[str, str]]:
    from tendon_model.statics import METRICS

    return {k: v for k, v in METRICS.items() if v[0] != "bool"}


def objective_names() -> list[str]:
    """Every name :func:`parse_objectives` accepts (``precision_band@W`` as a pattern)."""
    return [*SIMULATED_OBJECTIVES, _BAND, f"{_BAND}@W (W in mm)", *_statics_metrics()]


def _check_one(name: str) -> str:
    if name in SIMULATED_OBJECTIVES or name == _BAND:
        return name
    if name.startswith(_BAND + "@"):
        w = name.split("@", 1)[1].removesuffix("mm")
        try:
            v = float(w)
        except ValueError:
            raise ArgumentError(
                "objectives", name, f"{_BAND}@W needs a width W in mm, e.g. {_BAND}@50"
            ) from None
        lo, hi = _BAND_WIDTH_MM
        if not (math.isfinite(v) and lo <= v <= hi):
            raise ArgumentError("objectives", name, f"the width of {_BAND}@W must be in [{lo:g}, {hi:g}] mm")
        return f"{_BAND}@{v:g}"
    if name in _statics_metrics():
        return name
    raise UnknownKeyError("objective", name, objective_names())


def parse_objectives(spec: str | Sequence[str] | None) -> tuple[str, ...]:
    """The study's goals from ``"score,precision_band"`` or a list (default ``("score",)``).

    Raises
    ------
    UnknownKeyError, ArgumentError
        An unknown name, a bad ``precision_band@W`` width, a name given twice, or none.
    """
    if spec is None:
        return ("score",)
    items = [s.strip() for s in spec.split(",")] if isinstance(spec, str) else [str(s).strip() for s in spec]
    items = [s for s in items if s]
    if not items:
        raise ArgumentError("objectives", spec, "must name at least one goal")
    out = tuple(_check_one(s) for s in items)
    dup = [s for s in out if out.count(s) > 1]
    if dup:
        raise ArgumentError("objectives", dup[0], "each goal may be given once")
    return out


def objective_unit(name: str) -> str:
    """The unit of a goal (``1``, ``m``, ``N``, ...)."""
    if name in SIMULATED_OBJECTIVES:
        return SIMULATED_OBJECTIVES[name][0]
    if name.startswith(_BAND):
        return "N"
    return _statics_metrics()[name][0]


def needs_simulation(objectives: Sequence[str]) -> bool:
    """Whether any goal is simulated."""
    return any(o in SIMULATED_OBJECTIVES for o in objectives)


def statics_value(name: str, design: GripperDesign) -> float:
    """A quasi-static goal of one design (SI: N for the band and forces, m for lengths)."""
    if name.startswith(_BAND):
        from tendon_model.statics import PRECISION_WIDTH, precision_band

        width = PRECISION_WIDTH if name == _BAND else float(name.split("@", 1)[1]) * 1e-3
        return float(precision_band(design, width).band)
    from tendon_model.statics import design_metrics

    m = design_metrics(design)
    v: Any = m[name] if isinstance(m, dict) else getattr(m, name)
    return float(v[0] if hasattr(v, "__len__") else v)
