"""Sampling of the design space and the screened designs: :func:`screen` and :class:`ScreeningResult`."""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tendon_model.design import DESIGN_SPACE, OPTIMIZED, GripperDesign
from tendon_model.errors import UnknownKeyError

from .._util import check_int, versions
from . import io
from .metrics import compute_metrics
from .rules import FeasibilityRules, QuasiStaticObjective, apply_rules

__all__ = ["SAMPLING_METHODS", "ScreeningResult", "screen"]

#: Samplers of the design space :func:`screen` knows.
SAMPLING_METHODS: tuple[str, ...] = ("sobol", "lhs")


@dataclass
class ScreeningResult:
    """Screened designs with their metrics, rule outcomes and ranking.

    Attributes
    ----------
    X : numpy.ndarray, shape (N, 8)
        Design vectors (SI, eq. 1 order).
    metrics : dict of str to numpy.ndarray
        Statics metrics, shape (N,) each (SI).
    passed : dict of str to numpy.ndarray
        Per rule, True where the design passes it.
    objective : numpy.ndarray, shape (N,)
        Quasi-static objective J, dimensionless (NaN for infeasible designs).
    rules, objective_spec : dict
        The rules' thresholds (SI) and the objective's scale (N) and weights.
    seed : int
    method : str
        ``"sobol"`` or ``"lhs"``.
    constants : dict
        Non-optimized design fields used (SI).
    versions : dict
    wall_time : float
        s.
    """

    X: np.ndarray
    metrics: dict[str, np.ndarray]
    passed: dict[str, np.ndarray]
    objective: np.ndarray
    rules: dict[str, float]
    objective_spec: dict[str, float]
    seed: int
    method: str
    constants: dict[str, Any] = field(default_factory=dict)
    versions: dict[str, str] = field(default_factory=dict)
    wall_time: float = math.nan

    @property
    def n(self) -> int:
        """Number of screened designs."""
        return len(self.X)

    @property
    def feasible(self) -> np.ndarray:
        """True where every rule passes, shape (N,)."""
        ok = np.ones(self.n, dtype=bool)
        for v in self.passed.values():
            ok &= v
        return ok

    @property
    def order(self) -> np.ndarray:
        """Indices of the feasible designs, best objective first (ties by index)."""
        idx = np.flatnonzero(self.feasible)
        return idx[np.lexsort((idx, -self.objective[idx]))]

    def failed_rules(self, i: int) -> list[str]:
        """Names of the rules design ``i`` fails."""
        return [r for r in self.passed if not self.passed[r][i]]

    def top(self, k: int = 10) -> list[GripperDesign]:
        """The ``k`` best feasible designs as :class:`GripperDesign` (fewer if fewer are feasible).

        Raises
        ------
        ArgumentError
            ``k`` is not an integer >= 0.
        """
        k = check_int("k", k, 0)
        return [GripperDesign.from_vector(self.X[i], **self.constants) for i in self.order[:k]]

    def summary(self) -> dict[str, Any]:
        """Counts: designs, feasible, failures per rule; and the best design's objective."""
        order = self.order
        return {
            "n": self.n,
            "n_feasible": int(self.feasible.sum()),
            "failures": {r: int((~v).sum()) for r, v in self.passed.items()},
            "best_objective": float(self.objective[order[0]]) if len(order) else None,
            "seed": self.seed,
            "method": self.method,
            "wall_time_s": self.wall_time,
        }

    def to_dataframe(self):
        """One row per design: parameters (SI), metrics, ``ok_<rule>``, ``feasible``, ``failed``,
        ``objective`` and ``rank`` (1 = best feasible; 0 for infeasible)."""
        import pandas as pd

        cols: dict[str, Any] = {n: self.X[:, i] for i, n in enumerate(OPTIMIZED)}
        cols.update(self.metrics)
        for r, v in self.passed.items():
            cols[f"ok_{r}"] = v
        feas = self.feasible
        cols["feasible"] = feas
        names = list(self.passed)
        fail = np.stack([~self.passed[r] for r in names], axis=1) if names else np.zeros((self.n, 0), bool)
        cols["failed"] = [";".join(n for n, f in zip(names, row, strict=True) if f) for row in fail]
        cols["objective"] = self.objective
        rank = np.zeros(self.n, dtype=int)
        rank[self.order] = np.arange(1, len(self.order) + 1)
        cols["rank"] = rank
        return pd.DataFrame(cols)

    def metadata(self) -> dict[str, Any]:
        """Seed, method, rules, objective, constants, versions and summary, JSON-able."""
        return {
            "seed": self.seed,
            "method": self.method,
            "rules": self.rules,
            "objective": self.objective_spec,
            "constants": self.constants,
            "versions": self.versions,
            "wall_time_s": self.wall_time,
            "summary": self.summary(),
        }

    def save(self, path: str | Path) -> Path:
        """Write the table (``.csv`` or ``.parquet``) and ``<path>.meta.json`` beside it.

        The file is in the mm convention with the unit in every dimensional
        column's name (see :func:`analysis.screening.io.table_unit`), written
        atomically as a pair (see :func:`analysis.screening.io.write_table`);
        :meth:`to_dataframe` stays SI. Returns the path of the table.
        """
        return io.write_table(self, path)

    @classmethod
    def load(cls, path: str | Path) -> ScreeningResult:
        """Read a result written by :meth:`save`.

        Raises
        ------
        CrawlergripError
            The table or its ``.meta.json`` is missing or unreadable, lacks a
            required column or key, or the two do not belong together (see
            :func:`analysis.screening.io.read_table`).
        """
        return cls(**io.read_table(path))

    def plot(self, x: str = "grasp_force_min", y: str = "draw_in_band_width", ax=None):
        """Scatter of two columns, feasible designs coloured by objective; returns the Axes."""
        from ..plotting import plot_screening

        return plot_screening(self, x=x, y=y, ax=ax)


def screen(
    n: int,
    seed: int = 0,
    method: str = "sobol",
    rules: FeasibilityRules | None = None,
    objective: QuasiStaticObjective | None = None,
    constants: Mapping[str, Any] | None = None,
    metrics_fn: Callable | None = None,
    workers: int = 1,
    progress: bool = False,
) -> ScreeningResult:
    """Sample the design space, compute statics metrics, apply the rules, rank.

    Parameters
    ----------
    n : int
        Number of designs (>= 1). Sobol sampling is balanced for powers of two.
    seed : int
        Seed of the sampler (>= 0).
    method : {"sobol", "lhs"}
        Scrambled Sobol sequence or Latin hypercube, in the unit cube mapped by
        ``DESIGN_SPACE.from_unit`` (which respects the ``r_I <= R_I - delta`` bound).
    rules : FeasibilityRules, optional
    objective : QuasiStaticObjective, optional
    constants : mapping, optional
        Non-optimized design fields (SI) for every design.
    metrics_fn : callable, optional
        ``DesignBatch -> metrics``; default :func:`tendon_model.statics.design_metrics`.
    workers : int
        Processes over chunks of designs.
    progress : bool
        tqdm bar on stderr.

    Returns
    -------
    ScreeningResult

    Raises
    ------
    ArgumentError
        ``n`` or ``seed`` out of range.
    UnknownKeyError
        An unknown sampling method.
    """
    n = check_int("samples", n, 1)
    seed = check_int("seed", seed, 0)
    if method not in SAMPLING_METHODS:
        raise UnknownKeyError("sampling method", method, list(SAMPLING_METHODS))
    rules = rules or FeasibilityRules()
    objective = objective or QuasiStaticObjective()
    constants = dict(constants or {})
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*balance properties.*")  # non power-of-two Sobol n
        X = DESIGN_SPACE.sample(n, seed=seed, method=method)
    m = compute_metrics(X, metrics_fn, constants, workers=workers, progress=progress)
    T_max = float(constants.get("T_max", GripperDesign.__dataclass_fields__["T_max"].default))
    passed, J = apply_rules(rules, objective, m, T_max)
    return ScreeningResult(
        X=X,
        metrics=m,
        passed=passed,
        objective=J,
        rules=rules.to_dict(),
        objective_spec=objective.to_dict(),
        seed=seed,
        method=method,
        constants=constants,
        versions=versions(),
        wall_time=time.perf_counter() - t0,
    )
