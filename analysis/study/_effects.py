"""What a study's trials say about its parameters: importances and parameter-effect statistics.

:func:`_importances` asks ``optuna.importance`` (fANOVA, mean decrease in
impurity or PED-ANOVA, seeded); :func:`parameter_effects` gives Spearman rank
correlations of the score with each parameter and with ratios of them (the
paper's "meta-structure" idea, :data:`EFFECT_FEATURES`), each with a
bootstrap percentile interval. Parameters are SI here; ratios dimensionless.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from tendon_model.design import OPTIMIZED
from tendon_model.errors import UnknownKeyError

__all__ = ["IMPORTANCE_METHODS", "EFFECT_FEATURES", "parameter_effects"]


#: Importance evaluators by name.
IMPORTANCE_METHODS: tuple[str, ...] = ("fanova", "mdi", "ped-anova", "none")


#: Features whose effect on the score is estimated: the 8 parameters, ratios and the effective IP arm.
EFFECT_FEATURES: dict[str, str] = {
    **{k: f"parameter {k}" for k in OPTIMIZED},
    "R_I/r_I": "ratio of IP moment arm to IP pulley radius",
    "l_D/l_P": "ratio of distal to proximal phalanx length",
    "R_M/R_I": "ratio of MP to IP moment arm",
    "l_M/l_P": "ratio of palm width to proximal phalanx length",
    "R_I-r_I": "effective IP moment arm at full extension, mm",
}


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
