"""A study's trial table: one row per trial in the mm convention, with the unit in each column name.

:func:`_row` turns an Optuna trial into a row (``l_D_mm``, ``k_s_N_per_mm``,
``T_pt_N``, per-object mean lift heights ``h_<object>_m`` in m, the value,
the state and why a trial was pruned); :func:`_si_from_rows` reads the
parameters back in SI.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from tendon_model.design import OPTIMIZED

__all__ = ["PARAM_COLUMNS", "param_column"]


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


def _tally(items: Any) -> dict[str, int]:
    out: dict[str, int] = {}
    for i in items:
        out[str(i)] = out.get(str(i), 0) + 1
    return out
