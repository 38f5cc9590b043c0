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
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tendon_model.design import DESIGN_SPACE, OPTIMIZED, GripperDesign
from tendon_model.errors import UnknownKeyError

from .._util import json_safe, redact_url
from ._objective import CONFIG_ATTR
from ._storage import open_study

__all__ = [
    "StudyRecord",
    "IMPORTANCE_METHODS",
    "EFFECT_FEATURES",
    "parameter_effects",
    "paper_comparison",
    "plot_history",
]

#: Importance evaluators by name.
IMPORTANCE_METHODS: tuple[str, ...] = ("fanova", "mdi", "ped-anova", "none")

#: Column names (mm convention) of the 8 parameters in the trial table.
PARAM_COLUMNS: dict[str, str] = {
    "l_D": "l_D_mm",
    "l_P": "l_P_mm",
    "l_M": "l_M_mm",
    "r_I": "r_I_mm",
    "R_I": "R_I_mm",
    "R_M": "R_M_mm",
    "k_s": "k_s_N_per_mm",
    "T_pt": "T_pt_N",
}

#: Features whose effect on the score is estimated: the 8 parameters, ratios and the effective IP arm.
EFFECT_FEATURES: dict[str, str] = {
    **{k: f"parameter {k}" for k in OPTIMIZED},
    "R_I/r_I": "ratio of IP moment arm to IP pulley radius",
    "l_D/l_P": "ratio of distal to proximal phalanx length",
    "R_M/R_I": "ratio of MP to IP moment arm",
    "l_M/l_P": "ratio of palm width to proximal phalanx length",
    "R_I-r_I": "effective IP moment arm at full extension, mm",
}


def param_column(name: str) -> str:
    """The trial-table column of a design field, with its unit (mm convention): ``l_D_mm``,
    ``k_s_N_per_mm``, ``T_pt_N``, ``x_max_mm``, ``theta_ofs_rad``, ``mu_t`` (dimensionless)."""
    if name in PARAM_COLUMNS:
        return PARAM_COLUMNS[name]
    from ._searchspace import field_unit

    u = field_unit(name)
    return name if u == "1" else f"{name}_{u.replace('/', '_per_').replace(' ', '')}"


def _searched(config: Mapping[str, Any]) -> list[str]:
    """The fields a study searched, in field order (studies before search spaces: the eight)."""
    rec = (config or {}).get("search_space")
    if not rec:
        return list(OPTIMIZED)
    return list((rec.get("search") or {}).keys())


def _features(si: Mapping[str, np.ndarray], searched: Sequence[str] = OPTIMIZED) -> dict[str, np.ndarray]:
    f = {k: np.asarray(si[k], dtype=float) for k in OPTIMIZED}
    f["R_I/r_I"] = f["R_I"] / f["r_I"]
    f["l_D/l_P"] = f["l_D"] / f["l_P"]
    f["R_M/R_I"] = f["R_M"] / f["R_I"]
    f["l_M/l_P"] = f["l_M"] / f["l_P"]
    f["R_I-r_I"] = 1e3 * (f["R_I"] - f["r_I"])  # mm, like every length shown (ranks do not change)
    params = {k: np.asarray(si[k], dtype=float) for k in searched}
    ratios = {k: v for k, v in f.items() if k not in OPTIMIZED}
    return {**params, **ratios}


def _rank_rows(a: np.ndarray) -> np.ndarray:
    from scipy.stats import rankdata

    return rankdata(a, axis=-1)


def _corr_rows(rx: np.ndarray, ry: np.ndarray) -> np.ndarray:
    rx = rx - rx.mean(axis=-1, keepdims=True)
    ry = ry - ry.mean(axis=-1, keepdims=True)
    den = np.sqrt((rx**2).sum(axis=-1) * (ry**2).sum(axis=-1))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, (rx * ry).sum(axis=-1) / den, np.nan)


def parameter_effects(
    features: Mapping[str, np.ndarray], y: np.ndarray, n_boot: int = 1000, seed: int = 0, level: float = 0.95
) -> list[dict[str, Any]]:
    """Spearman rank correlation of ``y`` with each feature, with bootstrap intervals.

    Parameters
    ----------
    features : mapping of str to array, shape (N,)
        Feature values (any units; ranks are unit-free).
    y : array, shape (N,)
        Scores (dimensionless).
    n_boot : int
        Bootstrap resamples of the trials (0: no interval).
    seed : int
        Seed of the resampling.
    level : float
        Coverage of the percentile interval, in (0, 1).

    Returns
    -------
    list of dict
        Per feature: ``feature``, ``rho`` (Spearman), ``ci_low``, ``ci_high``,
        ``n``, ``description``; sorted by ``|rho|``, largest first. NaN when
        fewer than 3 trials or a constant feature.
    """
    y = np.asarray(y, dtype=float)
    n = y.size
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, n, size=(n_boot, n)) if n_boot and n >= 3 else None
    ry = _rank_rows(y) if n >= 3 else None
    ry_b = _rank_rows(y[idx]) if idx is not None else None
    alpha = (1.0 - level) / 2.0
    out = []
    for name, x in features.items():
        x = np.asarray(x, dtype=float)
        rho = lo = hi = math.nan
        if n >= 3:
            rho = float(_corr_rows(_rank_rows(x), ry))
            if idx is not None:
                boot = _corr_rows(_rank_rows(x[idx]), ry_b)
                boot = boot[np.isfinite(boot)]
                if boot.size:
                    lo, hi = (float(v) for v in np.quantile(boot, [alpha, 1.0 - alpha]))
        out.append(
            {
                "feature": name,
                "rho": rho,
                "ci_low": lo,
                "ci_high": hi,
                "n": int(n),
                "description": EFFECT_FEATURES.get(name, name),
            }
        )
    out.sort(key=lambda r: -abs(r["rho"]) if math.isfinite(r["rho"]) else 0.0)
    return out


def _num(v: Any) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return math.nan
    return f


def _row(t: Any, config: Mapping[str, Any] | None = None) -> dict[str, Any]:
    from ._trial import trial_value

    ua = t.user_attrs
    w = ua.get("worker") or {}
    v = trial_value(t, config)
    row: dict[str, Any] = {
        "number": t.number,
        "state": t.state.name,
        "value": _num(v) if v is not None else math.nan,
        "origin": ua.get("origin"),
        "mean_m": _num(ua.get("mean")),
        "minimum_m": _num(ua.get("minimum")),
        "wall_time_s": _num(ua.get("wall_time_s")),
        "pruned_reason": ua.get("pruned_reason"),
        "failed_rules": ",".join(ua.get("failed_rules", [])) or None,
        "error": ua.get("error"),
        "surplus": bool(ua.get("surplus", False)),
        "lost": ua.get("lost") is not None,
        "worker_host": w.get("host"),
        "worker_pid": w.get("pid"),
        "datetime_start": t.datetime_start.isoformat() if t.datetime_start else None,
        "duration_s": (t.datetime_complete - t.datetime_start).total_seconds()
        if t.datetime_complete and t.datetime_start
        else math.nan,
    }
    mm = ua.get("design_mm") or {}
    for k, col in PARAM_COLUMNS.items():
        row[col] = _num(mm.get(k))
    for k in mm:
        if k not in PARAM_COLUMNS:
            row[param_column(k)] = _num(mm.get(k))
    objs = (config or {}).get("objectives")
    if objs and len(objs) > 1:
        vals = t.values or [None] * len(objs)
        for name, x in zip(objs, vals, strict=False):
            row[f"goal_{name}"] = _num(x) if x is not None else math.nan
    if ua.get("pruned_at_step") is not None:
        row["pruned_at_step"] = ua.get("pruned_at_step")
    for o in ua.get("objects") or []:
        row[f"h_{o.get('object')}_m"] = _num(o.get("mean_lift_height"))
    return row


def _si_from_rows(
    rows: Sequence[Mapping[str, Any]], names: Sequence[str] = OPTIMIZED
) -> dict[str, np.ndarray]:
    from ._searchspace import _from_mm

    names = list(dict.fromkeys([*OPTIMIZED, *names]))
    return {
        k: np.array([_from_mm(k, _num(r.get(param_column(k)))) for r in rows], dtype=float) for k in names
    }


def _importances(
    study: Any, method: str, seed: int, config: Mapping[str, Any] | None = None
) -> tuple[dict[str, float] | None, str | None]:
    import optuna
    from optuna.trial import TrialState

    if method == "none":
        return None, "not computed"
    if method not in IMPORTANCE_METHODS:
        raise UnknownKeyError("importance method", method, IMPORTANCE_METHODS)
    n = len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
    if n < 4:
        return None, f"needs at least 4 complete trials, has {n}"
    imp = optuna.importance
    if method == "fanova":
        ev = imp.FanovaImportanceEvaluator(seed=seed)
    elif method == "mdi":
        ev = imp.MeanDecreaseImpurityImportanceEvaluator(seed=seed)
    else:
        ev = imp.PedAnovaImportanceEvaluator()
    target = None
    if len(study.directions) > 1:
        from ._trial import trial_value

        def target(t: Any) -> float:
            return trial_value(t, config)

    try:
        got = imp.get_param_importances(study, evaluator=ev, target=target)
        return {k: float(v) for k, v in got.items()}, None
    except ImportError as e:
        return None, f"{method} needs scikit-learn ({e.name or e})"
    except (ValueError, RuntimeError) as e:
        return None, f"{method} failed: {e}"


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


def _tally(items: Any) -> dict[str, int]:
    out: dict[str, int] = {}
    for i in items:
        out[str(i)] = out.get(str(i), 0) + 1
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
