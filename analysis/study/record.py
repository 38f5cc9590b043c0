"""The record of a study: history, parameter importances and parameter-effect statistics.

:class:`StudyRecord` reads every trial of an Optuna study written by
:func:`analysis.study.optimize` and offers

- the optimization history (per-object mean lift height and best score
  against the trial number, like the paper's history figure),
- parameter importances (``optuna.importance``; fANOVA by default, or mean
  decrease in impurity, both random forests seeded here, or PED-ANOVA),
- parameter-effect statistics from the accumulated trials, the paper's
  "meta-structure" idea: Spearman rank correlations of the score with each
  parameter and with ratios of parameters (``R_I/r_I``, ``l_D/l_P``,
  ``R_M/R_I``, ``l_M/l_P``) and with the effective IP moment arm at full
  extension ``R_I - r_I``, each with a bootstrap percentile interval.

Caveat on the statistics: TPE and CMA-ES sample where scores were good, so
correlations over their trials describe the sampled region, not the whole
box. A study run with ``sampler="random"`` gives unbiased effect estimates
(the paper's suggested "random sampling first" alternative).

Units: the trial table uses the mm convention with the unit in each column
name (``l_D_mm``, ``k_s_N_per_mm``, ``T_pt_N``); lift heights are m, the
score is dimensionless.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tendon_model.design import DESIGN_SPACE, OPTIMIZED, GripperDesign
from tendon_model.errors import UnknownKeyError

from .._util import json_safe, redact_url
from ._effects import EFFECT_FEATURES, IMPORTANCE_METHODS, _features, _importances, parameter_effects
from ._objective import CONFIG_ATTR
from ._rows import PARAM_COLUMNS, _num, _row, _searched, _si_from_rows, _tally, param_column
from ._storage import open_study

__all__ = [
    "StudyRecord",
    "IMPORTANCE_METHODS",
    "EFFECT_FEATURES",
    "parameter_effects",
    "paper_comparison",
    "plot_history",
]


@dataclass
class StudyRecord:
    """Every trial of a study, with importances and parameter-effect statistics.

    Build it with :meth:`from_study` or :meth:`load`.

    Attributes
    ----------
    study_name : str
        Study name.
    storage : str or None
        Storage (password redacted).
    config : dict
        The study's configuration (objective, objects, trials per object,
        scoring seed, sampler, seed, versions) as stored at creation.
    rows : list of dict
        One dict per trial (see :meth:`to_dataframe`).
    importances : dict or None
        Normalized importance of each Optuna parameter (``r_I`` appears as
        ``r_I_frac``, its fraction of ``[4 mm, R_I - delta]``); None when not
        computed (see ``importance_note``).
    importance_method : str
        ``fanova``, ``mdi``, ``ped-anova`` or ``none``.
    importance_note : str or None
        Why importances are missing.
    effects : list of dict
        Output of :func:`parameter_effects` over the complete trials.
    seed : int
        Seed of the importance forests and the bootstrap.
    n_boot : int
        Bootstrap resamples.
    """

    study_name: str
    storage: str | None
    config: dict[str, Any]
    rows: list[dict[str, Any]]
    importances: dict[str, float] | None = None
    importance_method: str = "fanova"
    importance_note: str | None = None
    effects: list[dict[str, Any]] = field(default_factory=list)
    seed: int = 0
    n_boot: int = 1000
    pareto: list[int] = field(default_factory=list)

    @property
    def searched(self) -> list[str]:
        """The design fields the study searched (its recorded space; older studies: Table I's eight)."""
        return _searched(self.config)

    @property
    def objectives(self) -> list[str]:
        """The study's goals (``["score"]`` unless it recorded others)."""
        return list(self.config.get("objectives") or ["score"])

    def base_design(self) -> GripperDesign:
        """The study's base design (SI): recorded, or the paper's with the recorded constants."""
        base = self.config.get("base_design_mm")
        if base:
            return GripperDesign.from_mm(**base)
        return GripperDesign.from_mm(
            **{**GripperDesign.paper_optimum().to_mm(), **(self.config.get("constants_mm") or {})}
        )

    def design_of(self, number: int) -> GripperDesign:
        """The design of trial ``number`` (SI) on the study's base design.

        Raises
        ------
        ArgumentError
            No such trial, or it has no design (e.g. it failed before its design was drawn).
        """
        from tendon_model.errors import ArgumentError

        row = next((r for r in self.rows if r["number"] == number), None)
        if row is None:
            raise ArgumentError(
                "trial", number, f"must be a trial of study {self.study_name!r} (0..{len(self.rows) - 1})"
            )
        return self._design_from_row(row, number)

    def _design_from_row(self, row: Mapping[str, Any], number: int) -> GripperDesign:
        from tendon_model.errors import ArgumentError

        names = list(dict.fromkeys([*OPTIMIZED, *self.searched]))
        si = _si_from_rows([row], names)
        vals = {k: float(v[0]) for k, v in si.items()}
        if not all(math.isfinite(v) for v in vals.values()):
            raise ArgumentError("trial", number, "has no recorded design (it ended before one was drawn)")
        fixed = (self.config.get("search_space") or {}).get("fixed") or {}
        base = self.base_design().to_mm()
        from ._searchspace import _to_mm

        return GripperDesign.from_mm(**{**base, **fixed, **{k: _to_mm(k, v) for k, v in vals.items()}})

    def pareto_rows(self) -> list[dict[str, Any]]:
        """Rows of the Pareto-front trials (multi-objective studies; empty otherwise), by number."""
        on = set(self.pareto)
        return [r for r in self.rows if r["number"] in on]

    @classmethod
    def from_study(
        cls,
        study: Any,
        storage: str | None = None,
        importance: str = "fanova",
        n_boot: int = 1000,
        seed: int = 0,
    ) -> StudyRecord:
        """Read a live :class:`optuna.Study`.

        Parameters
        ----------
        study : optuna.Study
            The study.
        storage : str, optional
            Its storage text (for the record only; the password is redacted).
        importance : {"fanova", "mdi", "ped-anova", "none"}
            Importance evaluator.
        n_boot : int
            Bootstrap resamples for the effect intervals.
        seed : int
            Seed of the forests and the bootstrap.
        """
        if importance not in IMPORTANCE_METHODS:
            raise UnknownKeyError("importance method", importance, IMPORTANCE_METHODS)
        trials = sorted(study.get_trials(deepcopy=False), key=lambda t: t.number)
        config = dict(study.user_attrs.get(CONFIG_ATTR, {}))
        rows = [_row(t, config) for t in trials]
        imps, note = _importances(study, importance, seed, config)
        pareto = sorted(t.number for t in study.best_trials) if len(study.directions) > 1 else []
        rec = cls(
            study_name=study.study_name,
            storage=redact_url(storage) if storage else None,
            config=dict(study.user_attrs.get(CONFIG_ATTR, {})),
            rows=rows,
            importances=imps,
            importance_method=importance,
            importance_note=note,
            seed=seed,
            n_boot=n_boot,
            pareto=pareto,
        )
        done = rec.complete_rows()
        if done:
            y = np.array([r["value"] for r in done])
            names = rec.searched
            feats = _features(_si_from_rows(done, names), names)
            rec.effects = parameter_effects(feats, y, n_boot=n_boot, seed=seed)
        return rec

    @classmethod
    def load(cls, study_name: str, storage: str | None = None, **kwargs: Any) -> StudyRecord:
        """Open a stored study (never creating one) and read it; kwargs as :meth:`from_study`."""
        study = open_study(study_name, storage, create=False, heartbeat_interval=None)
        return cls.from_study(study, storage=storage, **kwargs)

    def _count(self, state: str) -> int:
        return sum(r["state"] == state for r in self.rows)

    @property
    def n_complete(self) -> int:
        """Complete trials."""
        return self._count("COMPLETE")

    @property
    def n_pruned(self) -> int:
        """Pruned trials (infeasible by the quasi-static rules, or an unphysical simulation)."""
        return self._count("PRUNED")

    @property
    def n_failed(self) -> int:
        """Failed trials (errors and lost workers), surplus trials not included."""
        return sum(r["state"] == "FAIL" and not r["surplus"] for r in self.rows)

    @property
    def n_surplus(self) -> int:
        """Trials closed unevaluated because the budget was already taken."""
        return sum(r["surplus"] for r in self.rows)

    def complete_rows(self) -> list[dict[str, Any]]:
        """Rows of complete trials with a finite score and a design."""
        return [
            r
            for r in self.rows
            if r["state"] == "COMPLETE" and math.isfinite(r["value"]) and math.isfinite(r["l_D_mm"])
        ]

    @property
    def best(self) -> dict[str, Any] | None:
        """Row of the best complete trial (lowest number among ties), or None."""
        done = self.complete_rows()
        return max(done, key=lambda r: (r["value"], -r["number"])) if done else None

    def best_design(self) -> GripperDesign | None:
        """The best design (SI) on the study's base design, or None."""
        b = self.best
        if b is None:
            return None
        return self._design_from_row(b, b["number"])

    def best_params_mm(self) -> dict[str, float] | None:
        """The best design's 8 parameters and any other searched field, mm convention (lengths mm,
        k_s N/mm, T_pt N)."""
        b = self.best
        if b is None:
            return None
        out = {k: b[col] for k, col in PARAM_COLUMNS.items()}
        out.update({k: b.get(param_column(k)) for k in self.searched if k not in out})
        return out

    def objects(self) -> list[str]:
        """Object names seen in the trials, in first-seen order."""
        seen: dict[str, None] = {}
        for r in self.rows:
            for k in r:
                if k.startswith("h_") and k.endswith("_m"):
                    seen.setdefault(k[2:-2], None)
        return list(seen)

    def to_dataframe(self):
        """One row per trial (pandas): number, state, value (score), origin, the 8 parameters
        (``l_D_mm`` ... ``R_M_mm``, ``k_s_N_per_mm``, ``T_pt_N``), per-object mean lift heights
        ``h_<object>_m`` (m), ``mean_m``, ``minimum_m``, ``wall_time_s``, ``pruned_reason``,
        ``failed_rules``, ``error``, ``surplus``, ``lost``, worker and timing columns."""
        import pandas as pd

        return pd.DataFrame(self.rows)

    def history(self) -> dict[str, np.ndarray]:
        """Arrays for the history figure: ``number``, ``value``, ``best_so_far`` (NaN before the
        first complete trial) and ``h_<object>_m`` for each object (m)."""
        num = np.array([r["number"] for r in self.rows], dtype=float)
        val = np.array([r["value"] if r["state"] == "COMPLETE" else np.nan for r in self.rows])
        best = np.fmax.accumulate(np.where(np.isfinite(val), val, -np.inf)) if val.size else val
        best = np.where(np.isfinite(best), best, np.nan)
        out = {"number": num, "value": val, "best_so_far": best}
        for o in self.objects():
            out[f"h_{o}_m"] = np.array([_num(r.get(f"h_{o}_m")) for r in self.rows])
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-able summary: counts, best trial (parameters in the mm convention), importances,
        effects, configuration and units."""
        b = self.best
        best_objects = None
        if b is not None:
            best_objects = {o: b.get(f"h_{o}_m") for o in self.objects() if f"h_{o}_m" in b}
        extra: dict[str, Any] = {}
        if len(self.objectives) > 1:
            extra["objectives"] = self.objectives
            extra["pareto_front"] = [
                {
                    "trial": r["number"],
                    "values": {o: r.get(f"goal_{o}") for o in self.objectives},
                    "design_mm": self._design_mm(r),
                }
                for r in self.pareto_rows()
            ]
        return json_safe(
            {
                **extra,
                "study_name": self.study_name,
                "storage": self.storage,
                "n_trials": len(self.rows),
                "n_complete": self.n_complete,
                "n_pruned": self.n_pruned,
                "n_failed": self.n_failed,
                "n_running": self._count("RUNNING"),
                "n_waiting": self._count("WAITING"),
                "n_surplus": self.n_surplus,
                "pruned_reasons": _tally(r["pruned_reason"] for r in self.rows if r["state"] == "PRUNED"),
                "best_value": None if b is None else b["value"],
                "best_trial": None if b is None else b["number"],
                "best_params": self.best_params_mm(),
                "best_objects_mean_lift_height_m": best_objects,
                "importance_method": self.importance_method,
                "importances": self.importances,
                "importance_note": self.importance_note,
                "effects": self.effects,
                "effects_method": f"Spearman rank correlation with the score, {self.n_boot} bootstrap "
                f"resamples, 95% percentile interval, seed {self.seed}",
                "config": self.config,
                "units": {
                    "best_params": "mm convention: lengths mm, k_s N/mm, T_pt N",
                    "best_value": "1 (paper eq. 11)",
                    "lift heights": "m",
                },
            }
        )

    def _design_mm(self, row: Mapping[str, Any]) -> dict[str, float]:
        names = list(dict.fromkeys([*OPTIMIZED, *self.searched]))
        return {k: row.get(param_column(k)) for k in names}

    def pareto_figure(self) -> Any:
        """The Pareto front of a two-goal study (:func:`analysis.plotting.study.pareto_figure`): every
        complete trial by its two goals, the front joined and labelled with trial numbers."""
        from ..plotting.study import pareto_figure
        from ._metrics import objective_unit

        objs = self.objectives[:2]
        done = [r for r in self.rows if r["state"] == "COMPLETE"]
        xy = np.array([[r.get(f"goal_{o}", math.nan) for o in objs] for r in done]).reshape(-1, 2)
        front = [r for r in self.pareto_rows() if r["state"] == "COMPLETE"]
        fxy = np.array([[r.get(f"goal_{o}", math.nan) for o in objs] for r in front]).reshape(-1, 2)
        labels = [f"{o} ({objective_unit(o)})" for o in objs]
        title = f"study {self.study_name}: Pareto front, {len(front)} of {len(done)} complete trials"
        return pareto_figure(xy, fxy, [r["number"] for r in front], labels, title)

    def history_figure(self) -> Any:
        """The history figure (:func:`analysis.plotting.history_figure`): per-object mean lift
        height (m) of every complete trial and the best score so far against the trial number."""
        from ..plotting.study import history_figure

        title = f"study {self.study_name}: {self.n_complete} complete, {self.n_pruned} pruned"
        return history_figure(self.history(), self.objects(), title)

    def figures(self) -> dict[str, Any]:
        """The study's figures by name (bare matplotlib Figures): ``history``, ``importances``
        (when computed; :func:`analysis.plotting.importance_figure`) and ``effects`` (Spearman rho
        of the score with each parameter and ratio, with bootstrap intervals; when computed)."""
        from ..plotting.study import effects_figure, importance_figure

        out = {"history": self.history_figure()}
        if len(self.objectives) > 1:
            out["pareto"] = self.pareto_figure()
        if self.importances:
            title = f"parameter importances ({self.importance_method}, normalized)"
            out["importances"] = importance_figure(self.importances, title)
        if self.effects:
            out["effects"] = effects_figure(self.effects)
        return out

    def plot(self, directory: str | Path) -> list[Path]:
        """Write ``history.png``, ``importances.png`` and ``effects.png`` (those of :meth:`figures`)
        to a folder (created if missing).

        Returns the paths written.
        """
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        out = []
        for name, fig in self.figures().items():
            out.append(d / f"{name}.png")
            fig.savefig(out[-1], dpi=120)
        return out


def paper_comparison(design: GripperDesign, tol: float = 0.05) -> dict[str, Any]:
    """Compare a design with the paper's Table I optimum and its findings.

    Parameters
    ----------
    design : GripperDesign
        The design (e.g. a study's best).
    tol : float
        A parameter is "at a bound" within this fraction of its range.

    Returns
    -------
    dict
        ``table``: per parameter, the design's and the paper's values (mm
        convention) and the bounds; ``findings``: whether R_M and l_M sit at
        their upper bounds and R_I at its lower bound (the paper's finding for
        each), and the effective IP moment arm ``R_I*sqrt(1+sin theta_I) - r_I``
        at theta_I = 0 and pi/2, mm, for this design and the paper's.
    """
    paper = GripperDesign.paper_optimum()
    rows = []
    for name, lo, hi, unit in DESIGN_SPACE.bounds_mm():
        if name == "r_I":
            hi = (design.R_I - DESIGN_SPACE.delta) * 1e3
        rows.append(
            {
                "parameter": name,
                "unit": unit,
                "design": design.to_mm()[name],
                "paper": paper.to_mm()[name],
                "lower": lo,
                "upper": hi,
            }
        )
    lo = dict(zip(DESIGN_SPACE.names, DESIGN_SPACE.lower, strict=True))
    hi = dict(zip(DESIGN_SPACE.names, DESIGN_SPACE.upper, strict=True))

    def at(name: str, side: str) -> bool:
        v, a, b = getattr(design, name), lo[name], hi[name]
        return bool(v >= b - tol * (b - a)) if side == "upper" else bool(v <= a + tol * (b - a))

    def arm(d: GripperDesign, theta: float) -> float:
        return float((d.R_I * math.sqrt(1.0 + math.sin(theta)) - d.r_I) * 1e3)

    findings = {
        "R_M_at_upper_bound": {"design": at("R_M", "upper"), "paper": True},
        "l_M_at_upper_bound": {"design": at("l_M", "upper"), "paper": True},
        "R_I_at_lower_bound": {"design": at("R_I", "lower"), "paper": True},
        "effective_IP_arm_mm": {
            "design": {"theta_0": arm(design, 0.0), "theta_90deg": arm(design, math.pi / 2)},
            "paper": {"theta_0": arm(paper, 0.0), "theta_90deg": arm(paper, math.pi / 2)},
            "range_in_box_theta_0": [DESIGN_SPACE.delta * 1e3, (hi["R_I"] - lo["r_I"]) * 1e3],
        },
        "tolerance": f"at a bound = within {tol:.0%} of the parameter's range",
    }
    return {"table": rows, "findings": findings}


def plot_history(record: StudyRecord, path: str | Path) -> Path:
    """Write the record's history figure (:meth:`StudyRecord.history_figure`) to ``path``.

    Parameters
    ----------
    record : StudyRecord
        The study's record.
    path : str or Path
        Image file (PNG, or any format matplotlib writes).

    Returns
    -------
    Path
    """
    record.history_figure().savefig(path, dpi=120)
    return Path(path)
