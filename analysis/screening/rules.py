"""The named feasibility rules of screening and the quasi-static objective that ranks feasible designs."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from tendon_model.design import DesignBatch, GripperDesign
from tendon_model.errors import UnknownKeyError

from .._util import check_float
from .metrics import batch_metrics

__all__ = ["RULE_NAMES", "FeasibilityRules", "QuasiStaticObjective", "apply_rules"]

#: Names of the feasibility rules, in the order they are checked.
RULE_NAMES: tuple[str, ...] = ("grasp_force", "aperture", "switch_range", "no_ejection", "crawler_band")

#: The metrics the rules read.
_RULE_METRICS: tuple[str, ...] = (
    "grasp_force_min",
    "aperture_rest",
    "T_switch_b",
    "T_switch_c",
    "ejection_free_fraction",
    "draw_in_band_width",
)


@dataclass(frozen=True)
class FeasibilityRules:
    """The named feasibility rules of screening (see :mod:`analysis.screening`).

    Parameters
    ----------
    min_grasp_force : float
        Least parallel-grasp force over the object widths at T_max, N.
    max_object_width : float
        Widest object to be grasped, m (the 150 mm boxes).
    aperture_clearance : float
        Clearance the open hand needs beyond the widest object, m.
    min_ejection_free_fraction : float
        Least fraction of the enveloping grasp-state map free of ejection, in [0, 1].
    min_band_width : float
        The crawler's draw-in tension band must be wider than this, N.

    Raises
    ------
    ArgumentError
        A threshold that is not a finite number, a negative one, or a fraction outside [0, 1].
    """

    min_grasp_force: float = 20.0
    max_object_width: float = 0.150
    aperture_clearance: float = 0.010
    min_ejection_free_fraction: float = 0.5
    min_band_width: float = 0.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            hi = 1.0 if f.name == "min_ejection_free_fraction" else None
            check_float(f.name, getattr(self, f.name), 0.0, hi)

    def evaluate(self, metrics: Mapping[str, np.ndarray], T_max: np.ndarray | float) -> dict[str, np.ndarray]:
        """Which designs pass each rule.

        Parameters
        ----------
        metrics : mapping of str to array, shape (N,)
            Statics metrics (SI).
        T_max : float or array, shape (N,)
            Each design's maximum tension, N.

        Returns
        -------
        dict of str to bool array, shape (N,)
            ``True`` where the design passes the rule, keyed by :data:`RULE_NAMES`.
        """
        m = {k: np.asarray(v, dtype=float) for k, v in metrics.items()}
        for k in _RULE_METRICS:
            if k not in m:
                raise UnknownKeyError("metric", k, sorted(m))
        with np.errstate(invalid="ignore"):
            return {
                "grasp_force": m["grasp_force_min"] >= self.min_grasp_force,
                "aperture": m["aperture_rest"] > self.max_object_width + self.aperture_clearance,
                "switch_range": (m["T_switch_b"] > 0)
                & (m["T_switch_b"] < m["T_switch_c"])
                & (m["T_switch_c"] < T_max),
                "no_ejection": m["ejection_free_fraction"] >= self.min_ejection_free_fraction,
                "crawler_band": m["draw_in_band_width"] > self.min_band_width,
            }

    def check(self, design: GripperDesign, metrics_fn: Callable | None = None) -> list[str]:
        """Names of the rules a design fails (empty when feasible).

        Parameters
        ----------
        design : GripperDesign
            The design (SI).
        metrics_fn : callable, optional
            ``DesignBatch -> metrics``; default the statics design metrics.
        """
        ok = self.evaluate(batch_metrics(DesignBatch.from_designs([design]), metrics_fn), design.T_max)
        return [r for r in RULE_NAMES if not bool(ok[r][0])]

    def to_dict(self) -> dict[str, float]:
        """The thresholds as a dict (SI)."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class QuasiStaticObjective:
    """The quasi-static figure of merit that ranks feasible designs (larger is better).

    ``J = w_force * grasp_force_min / F_ref + w_flat * grasp_force_flatness
    + w_band * draw_in_band_width / T_max + w_eject * ejection_free_fraction``

    Each term is dimensionless and of order one: the weakest parallel grasp
    relative to the required force (the paper's prototype criterion), how
    flat the force is against object size (the paper's stated goal for the
    parallel grasp), the width of the crawler's working tension band relative
    to the motor range, and the share of enveloping grasps that do not eject
    the object (the paper's observation on large distal moment arms).

    Parameters
    ----------
    F_ref : float
        Force scale, N (default 20 N, the feasibility threshold).
    w_force, w_flat, w_band, w_eject : float
        Weights, dimensionless.

    Raises
    ------
    ArgumentError
        ``F_ref`` is not a finite number > 0.
    """

    F_ref: float = 20.0
    w_force: float = 1.0
    w_flat: float = 1.0
    w_band: float = 1.0
    w_eject: float = 1.0

    def __post_init__(self) -> None:
        check_float("F_ref", self.F_ref, 0.0, lo_open=True)

    def __call__(self, metrics: Mapping[str, Any], T_max: Any) -> Any:
        """J of metrics given as arrays (NumPy) or symbols (CasADi); same formula for both."""
        return (
            self.w_force * metrics["grasp_force_min"] / self.F_ref
            + self.w_flat * metrics["grasp_force_flatness"]
            + self.w_band * metrics["draw_in_band_width"] / T_max
            + self.w_eject * metrics["ejection_free_fraction"]
        )

    def to_dict(self) -> dict[str, float]:
        """Scale and weights as a dict."""
        return dataclasses.asdict(self)


def apply_rules(
    rules: FeasibilityRules,
    objective: QuasiStaticObjective,
    metrics: Mapping[str, np.ndarray],
    T_max: float,
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The rule outcomes and the objective of many designs, as screening records them.

    Parameters
    ----------
    rules, objective
        The feasibility rules and the objective.
    metrics : mapping of str to array, shape (N,)
        Statics metrics (SI).
    T_max : float
        The designs' maximum tension, N.

    Returns
    -------
    passed : dict of str to bool array, shape (N,)
        As :meth:`FeasibilityRules.evaluate`.
    J : numpy.ndarray, shape (N,)
        The objective, dimensionless; NaN for a design that fails a rule or whose objective is not finite.
    """
    passed = rules.evaluate(metrics, T_max)
    feas = np.logical_and.reduce(list(passed.values()))
    with np.errstate(invalid="ignore", divide="ignore"):
        J = np.asarray(objective(metrics, T_max), dtype=float)
    return passed, np.where(feas & np.isfinite(J), J, np.nan)
