"""Calibration of the transmission-friction constants against measurements on a prototype.

The paper's two-stage workflow (Ko 2020, Sec. VI-B): build the frictionless
optimum, identify the friction on the prototype, optimize again on the
identified model. :func:`read_measurements` reads what a user measured,
:func:`calibrate` fits ``mu_t``, ``F_sl`` and/or ``tau_f`` (see
:data:`tendon_model.design.FRICTION_FIELDS`) by bounded least squares
(:func:`scipy.optimize.least_squares`) on the quasi-static model, and the
fitted design is an ordinary design file.

Measurement file
----------------
A CSV file, ``#`` lines are comments. Columns are named with their unit in
brackets; each row holds one measurement, in exactly one of the measured
columns:

========================  ==========================================================
column                    meaning
========================  ==========================================================
``grasp_force [N]``       parallel grasp force (free crawler) at ``width`` and ``T_m``
``T_switch_b [N]``        motor tension at which the slider starts to move (unloaded)
``T_switch_c [N]``        motor tension at which the slider reaches its end (unloaded)
``theta_M [deg]``         MP angle of the hand closing in the air at ``T_m``
``width [mm]``            object width between the DP faces (``grasp_force`` rows)
``T_m [N]``               motor tension (``grasp_force`` and ``theta_M`` rows)
``direction``             optional: ``closing`` (default, tension rising) or ``releasing``
========================  ==========================================================

Units: lengths ``mm`` or ``m``, forces ``N``, angles ``deg`` or ``rad``.

Fit
---
Residuals are relative, ``(model - measured) / |measured|``: each point
counts by its own size, so forces and angles mix. Standard errors come from
the Jacobian at the optimum, ``cov = s^2 (J^T J)^-1`` with
``s^2 = sum(r^2) / (n - p)``; the correlation matrix is ``cov`` normalized.
A Jacobian that does not have full rank (a parameter no measurement depends
on, or two that the data cannot tell apart) raises
:class:`CalibrationError` naming the parameter.
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tendon_model.design import FRICTION_FIELDS, GripperDesign
from tendon_model.errors import CrawlergripError, InputFileError, UnknownKeyError

__all__ = [
    "QUANTITIES",
    "FIT_BOUNDS",
    "CalibrationError",
    "Measurements",
    "CalibrationResult",
    "read_measurements",
    "predict",
    "calibrate",
    "check_measurements",
    "RANGES",
]

#: Measurable quantities: SI unit, accepted file units with their factor to SI, needed inputs.
QUANTITIES: dict[str, tuple[str, dict[str, float], tuple[str, ...]]] = {
    "grasp_force": ("N", {"N": 1.0}, ("width", "T_m")),
    "T_switch_b": ("N", {"N": 1.0}, ()),
    "T_switch_c": ("N", {"N": 1.0}, ()),
    "theta_M": ("rad", {"deg": math.pi / 180, "rad": 1.0}, ("T_m",)),
}
_INPUTS: dict[str, tuple[str, dict[str, float]]] = {
    "width": ("m", {"mm": 1e-3, "m": 1.0}),
    "T_m": ("N", {"N": 1.0}),
}
#: Bounds of the fitted constants (SI) and the scale the optimizer works in.
FIT_BOUNDS: dict[str, tuple[float, float, float]] = {
    "mu_t": (0.0, 1.0, 0.1),
    "F_sl": (0.0, 50.0, 5.0),
    "tau_f": (0.0, 0.5, 0.01),
}


class CalibrationError(CrawlergripError):
    """The measurements cannot be fitted: too few, or they do not identify a parameter."""


@dataclass
class Measurements:
    """Measurements read from a file, SI units; arrays of length ``n``.

    Attributes
    ----------
    quantity : numpy.ndarray of str
        Names from :data:`QUANTITIES`.
    value : numpy.ndarray
        Measured values, SI (N or rad).
    width : numpy.ndarray
        Object width, m (nan where not needed).
    T_m : numpy.ndarray
        Motor tension, N (nan where not needed).
    direction : numpy.ndarray of str
        ``"closing"`` or ``"releasing"``.
    source : str
        Where they came from.
    """

    quantity: np.ndarray
    value: np.ndarray
    width: np.ndarray
    T_m: np.ndarray
    direction: np.ndarray
    source: str = ""

    def __len__(self) -> int:
        return len(self.value)

    def rows(self) -> list[dict[str, Any]]:
        """One dict per measurement (SI)."""
        return [
            {
                "quantity": str(self.quantity[i]),
                "value": float(self.value[i]),
                "unit": QUANTITIES[str(self.quantity[i])][0],
                "width_m": float(self.width[i]),
                "T_m_N": float(self.T_m[i]),
                "direction": str(self.direction[i]),
            }
            for i in range(len(self))
        ]


_HEADER = re.compile(r"^\s*([A-Za-z_]\w*)\s*(?:\[\s*([^\]]*?)\s*\])?\s*$")


def read_measurements(path: str | Path) -> Measurements:
    """Read a measurement CSV (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The ``.csv`` file.

    Returns
    -------
    Measurements

    Raises
    ------
    InputFileError
        Not readable, no header, a column without a unit, an unknown unit,
        a row with no or two measured values, a missing input.
    UnknownKeyError
        An unknown column.
    """
    from tendon_model.io import read_input_file

    path = Path(path)
    raw = read_input_file(path, "measurement file", (".csv",))
    try:
        text = raw.decode("utf-8-sig")  # a spreadsheet's CSV starts with a byte-order mark
    except UnicodeDecodeError:
        raise InputFileError("measurement file", path, "is not UTF-8 text") from None
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise InputFileError("measurement file", path, "holds no header and no rows")
    reader = list(csv.reader(io.StringIO("\n".join(lines))))
    header, body = reader[0], reader[1:]
    cols: dict[str, tuple[int, float]] = {}
    seen: dict[str, int] = {}
    dir_col = None
    known = [*(f"{q} [{'|'.join(u)}]" for q, (_, u, _) in QUANTITIES.items())]
    known += [f"{k} [{'|'.join(u)}]" for k, (_, u) in _INPUTS.items()] + ["direction"]
    for j, h in enumerate(header):
        m = _HEADER.match(h)
        if not m:
            raise InputFileError("measurement file", path, f"column {h!r} is not 'name [unit]'")
        name, unit = m.group(1), m.group(2)
        if name in seen:
            raise InputFileError(
                "measurement file", path, f"column {name!r} appears twice (columns {seen[name] + 1}, {j + 1})"
            )
        seen[name] = j
        if name == "direction":
            dir_col = j
            continue
        table = QUANTITIES.get(name, (None, None, None))[1] or (_INPUTS[name][1] if name in _INPUTS else None)
        if table is None:
            raise UnknownKeyError("measurement column", h.strip(), known)
        if unit is None or unit not in table:
            raise InputFileError(
                "measurement file",
                path,
                f"column {name!r} needs its unit in brackets, one of {sorted(table)}",
            )
        cols[name] = (j, table[unit])
    if not any(q in cols for q in QUANTITIES):
        raise InputFileError("measurement file", path, f"has no measured column (one of {list(QUANTITIES)})")
    out: dict[str, list] = {"quantity": [], "value": [], "width": [], "T_m": [], "direction": []}
    for i, row in enumerate(body, start=2):

        def cell(name: str, row=row, i=i) -> float:
            if name not in cols or cols[name][0] >= len(row) or not row[cols[name][0]].strip():
                return math.nan
            s = row[cols[name][0]].strip()
            try:
                v = float(s)
            except ValueError:
                raise InputFileError(
                    "measurement file", path, f"row {i}: {name} {s!r} is not a number"
                ) from None
            if not math.isfinite(v):
                raise InputFileError("measurement file", path, f"row {i}: {name} must be finite")
            return v * cols[name][1]

        filled = [q for q in QUANTITIES if not math.isnan(cell(q))]
        if len(filled) != 1:
            raise InputFileError(
                "measurement file",
                path,
                f"row {i}: needs exactly one measured value, found {len(filled) or 'none'}",
            )
        q = filled[0]
        for need in QUANTITIES[q][2]:
            if math.isnan(cell(need)):
                raise InputFileError("measurement file", path, f"row {i}: {q} needs {need}")
        why = _out_of_range(q, cell(q), cell("width"), cell("T_m"))
        if why:
            raise InputFileError("measurement file", path, f"row {i}: {why}")
        d = (
            row[dir_col].strip()
            if dir_col is not None and dir_col < len(row) and row[dir_col].strip()
            else "closing"
        )
        if d not in ("closing", "releasing"):
            raise UnknownKeyError("direction", d, ["closing", "releasing"])
        out["quantity"].append(q)
        out["value"].append(cell(q))
        out["width"].append(cell("width"))
        out["T_m"].append(cell("T_m"))
        out["direction"].append(d)
    if not out["value"]:
        raise InputFileError("measurement file", path, "holds a header but no measurements")
    return Measurements(
        np.array(out["quantity"]),
        np.array(out["value"], dtype=float),
        np.array(out["width"], dtype=float),
        np.array(out["T_m"], dtype=float),
        np.array(out["direction"]),
        str(path),
    )


#: Ranges a measurement of this kind of gripper can have (SI): (low, high, unit shown, scale shown).
#: Forces and tensions are > 0 and at most 10 kN (the bound of T_max); an MP angle lies in (0, pi)
#: rad; a width in (0, 1] m (the largest object). A value outside is a sign error or a unit
#: mix-up (a width in mm under ``[m]``, degrees under ``[rad]``).
RANGES: dict[str, tuple[float, float, str, float]] = {
    "grasp_force": (0.0, 1e4, "N", 1.0),
    "T_switch_b": (0.0, 1e4, "N", 1.0),
    "T_switch_c": (0.0, 1e4, "N", 1.0),
    "theta_M": (0.0, math.pi, "deg", 180 / math.pi),
    "width": (0.0, 1.0, "mm", 1e3),
    "T_m": (0.0, 1e4, "N", 1.0),
}


def _out_of_range(q: str, value: float, width: float, T_m: float) -> str:
    """Why a measurement (SI) is outside :data:`RANGES` ("" when it is inside); NaN inputs are skipped."""
    for name, v in ((q, value), ("width", width), ("T_m", T_m)):
        if name != q and (math.isnan(v) or name not in QUANTITIES[q][2]):
            continue
        lo, hi, unit, f = RANGES[name]
        if not (lo < v <= hi):
            return (
                f"{name} {v * f:.6g} {unit} is outside ({lo * f:g}, {hi * f:.6g}] {unit} "
                "(a sign error or a unit mix-up?)"
            )
    return ""


def check_measurements(meas: Measurements) -> None:
    """Refuse measurements that no fit can use: unknown quantities, NaN or out-of-range values.

    :func:`read_measurements` checks the same per row; this checks a
    :class:`Measurements` built in Python.

    Raises
    ------
    CalibrationError
        Naming the measurement (index from 0) and the bound.
    """
    n = len(meas)
    for name in ("quantity", "width", "T_m", "direction"):
        if len(getattr(meas, name)) != n:
            raise CalibrationError(f"measurements: {name} has {len(getattr(meas, name))} entries, value {n}")
    for i in range(n):
        q = str(meas.quantity[i])
        if q not in QUANTITIES:
            raise UnknownKeyError("measured quantity", q, list(QUANTITIES))
        v, w, t = float(meas.value[i]), float(meas.width[i]), float(meas.T_m[i])
        if not math.isfinite(v):
            raise CalibrationError(f"measurement {i} ({q}): value {v} must be finite")
        for need, x in (("width", w), ("T_m", t)):
            if need in QUANTITIES[q][2] and not math.isfinite(x):
                raise CalibrationError(f"measurement {i} ({q}): {need} must be finite, not {x}")
        why = _out_of_range(q, v, w, t)
        if why:
            raise CalibrationError(f"measurement {i}: {why}")
        if str(meas.direction[i]) not in ("closing", "releasing"):
            raise UnknownKeyError("direction", str(meas.direction[i]), ["closing", "releasing"])


def predict(design: GripperDesign, meas: Measurements) -> np.ndarray:
    """The model's value of every measurement, SI, shape ``(n,)``.

    Parameters
    ----------
    design : GripperDesign
        The design with its friction constants.
    meas : Measurements
        What to predict.

    Returns
    -------
    numpy.ndarray
        ``grasp_force``: :func:`~tendon_model.statics.parallel_grasp` (free crawler),
        N; ``T_switch_b``/``T_switch_c``: :func:`~tendon_model.statics.free_switch_tensions`,
        N; ``theta_M``: MP angle of :func:`~tendon_model.statics.free_closing`, rad.
    """
    from tendon_model.statics import free_closing, free_switch_tensions, parallel_grasp
    from tendon_model.statics._model import as_paired

    out = np.full(len(meas), np.nan)
    for d in ("closing", "releasing"):
        sel = meas.direction == d
        g = sel & (meas.quantity == "grasp_force")
        if g.any():
            out[g] = parallel_grasp(design, meas.width[g], meas.T_m[g], direction=d).force
        s = sel & np.isin(meas.quantity, ["T_switch_b", "T_switch_c"])
        if s.any():
            db, _ = as_paired(design, d)
            Tb, Tc = free_switch_tensions(db)
            out[sel & (meas.quantity == "T_switch_b")] = float(Tb[0])
            out[sel & (meas.quantity == "T_switch_c")] = float(Tc[0])
        t = sel & (meas.quantity == "theta_M")
        if t.any():
            out[t] = free_closing(design, meas.T_m[t], direction=d).q[:, 0]
    return out


@dataclass
class CalibrationResult:
    """A fit of friction constants. SI units.

    Attributes
    ----------
    design : GripperDesign
        The base design with the fitted constants.
    names : tuple of str
        Fitted parameters.
    values, std_errors : numpy.ndarray
        Estimates and their standard errors (1 for ``mu_t``, N, N m).
    correlation : numpy.ndarray, (p, p)
        Correlation matrix of the estimates.
    measured, model, residual : numpy.ndarray
        Per point: the measurement, the fitted model's value (SI) and the
        relative residual ``(model - measured)/|measured|``.
    rms : float
        Root mean square of the relative residuals.
    nfev : int
        Model evaluations.
    message : str
        The optimizer's message.
    measurements : Measurements
    """

    design: GripperDesign
    names: tuple[str, ...]
    values: np.ndarray
    std_errors: np.ndarray
    correlation: np.ndarray
    measured: np.ndarray
    model: np.ndarray
    residual: np.ndarray
    rms: float
    nfev: int
    message: str
    measurements: Measurements = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (SI)."""
        return {
            "fitted": {
                n: {"value": float(v), "std_error": float(s), "unit": _UNITS[n]}
                for n, v, s in zip(self.names, self.values, self.std_errors, strict=True)
            },
            "correlation": self.correlation.tolist(),
            "rms_relative_residual": self.rms,
            "points": [
                {**r, "model": float(m), "relative_residual": float(e)}
                for r, m, e in zip(self.measurements.rows(), self.model, self.residual, strict=True)
            ],
            "nfev": self.nfev,
            "message": self.message,
            "source": self.measurements.source,
        }


_UNITS = {"mu_t": "1", "F_sl": "N", "tau_f": "N m"}


def _parse_fit(fit: str | tuple[str, ...] | list[str]) -> tuple[str, ...]:
    names = tuple(n.strip() for n in (fit.split(",") if isinstance(fit, str) else fit) if n.strip())
    if not names:
        raise CalibrationError(f"fit names no parameter; choose from {', '.join(FRICTION_FIELDS)}")
    for n in names:
        if n not in FRICTION_FIELDS:
            raise UnknownKeyError("fit parameter", n, FRICTION_FIELDS)
    if len(set(names)) != len(names):
        raise CalibrationError(f"fit names a parameter twice: {','.join(names)}")
    return names


def _check_rank(J: np.ndarray, names: tuple[str, ...], where: str) -> None:
    norms = np.linalg.norm(J, axis=0)
    scale = max(float(norms.max()), 1e-300)
    for n, v in zip(names, norms, strict=True):
        if v <= 1e-8 * scale or v == 0.0:
            raise CalibrationError(
                f"the measurements cannot identify {n}: no measured quantity depends on it {where} "
                "(add measurements that do, e.g. T_switch_b/T_switch_c rows for F_sl, or fit fewer)"
            )
    s_val, V = np.linalg.svd(J / norms, full_matrices=False)[1:]
    if s_val[-1] <= 1e-6 * s_val[0]:
        k = int(np.argmax(np.abs(V[-1])))
        others = [names[i] for i in np.argsort(-np.abs(V[-1])) if i != k and abs(V[-1][i]) > 0.1]
        raise CalibrationError(
            f"the measurements cannot identify {names[k]}: its effect cannot be told apart from "
            f"{', '.join(others) or 'the others'} {where} (rank-deficient Jacobian); fit fewer parameters"
        )


def _warn_at_bounds(names: tuple[str, ...], values: np.ndarray) -> None:
    """Warn (once per parameter) when a fitted value sits on a bound of :data:`FIT_BOUNDS`.

    A fit stuck on its upper bound means the data ask for more friction than
    the range allows (often a unit mix-up); on the lower bound, less than none
    (the measurements are above the frictionless model's): either way the
    value is not an estimate.
    """
    import warnings

    from tendon_model.errors import CrawlergripWarning

    for k, v in zip(names, values, strict=True):
        lo, hi, sc = FIT_BOUNDS[k]
        if v >= hi - 1e-6 * sc:
            side = "upper"
        elif v <= lo + 1e-6 * sc and lo > 0:
            side = "lower"
        else:
            continue
        warnings.warn(
            f"calibration: {k} = {v:.6g} is at the {side} bound of its fit range [{lo:g}, {hi:g}]; "
            "it is not an estimate (do the measurements' units and the design match the prototype?)",
            CrawlergripWarning,
            stacklevel=3,
        )


def calibrate(
    design: GripperDesign,
    measurements: Measurements | str | Path,
    fit: str | tuple[str, ...] | list[str] = ("mu_t",),
    x0: dict[str, float] | None = None,
) -> CalibrationResult:
    """Fit friction constants of ``design`` to measurements (bounded least squares).

    Parameters
    ----------
    design : GripperDesign
        The prototype's design (its other constants are kept).
    measurements : Measurements or path
        The data, or a CSV file for :func:`read_measurements`.
    fit : str or sequence of str
        Parameters to fit, e.g. ``"mu_t,F_sl"`` (from ``FRICTION_FIELDS``).
    x0 : dict, optional
        Starting values (SI); default the design's value, or a tenth of the
        upper bound's scale where that is 0.

    Returns
    -------
    CalibrationResult

    Raises
    ------
    CalibrationError
        Fewer measurements than parameters, a measurement that is NaN or out
        of range (:func:`check_measurements`), or a parameter the data cannot
        identify.

    Warns
    -----
    CrawlergripWarning
        A fitted value on a bound of its range (not an estimate).
    """
    from scipy.optimize import least_squares

    meas = measurements if isinstance(measurements, Measurements) else read_measurements(measurements)
    check_measurements(meas)
    names = _parse_fit(fit)
    n, p = len(meas), len(names)
    if n <= p:
        raise CalibrationError(
            f"{n} measurements cannot fit {p} parameters with standard errors (need > {p})"
        )
    scale = np.array([FIT_BOUNDS[k][2] for k in names])
    lo = np.array([FIT_BOUNDS[k][0] for k in names]) / scale
    hi = np.array([FIT_BOUNDS[k][1] for k in names]) / scale
    start = []
    for k in names:
        v = (x0 or {}).get(k, getattr(design, k))
        start.append(v if v > 0 else 0.5 * FIT_BOUNDS[k][2])
    u0 = np.clip(np.array(start) / scale, lo, hi)
    y = meas.value
    denom = np.maximum(np.abs(y), 1e-12)

    def with_(u: np.ndarray) -> GripperDesign:
        return design.replace(**{k: float(v) for k, v in zip(names, u * scale, strict=True)})

    def fun(u: np.ndarray) -> np.ndarray:
        r = (predict(with_(u), meas) - y) / denom
        return np.where(np.isfinite(r), r, 1e3)

    step = 1e-3
    # Identification check at the start: forward differences of the residuals.
    r0 = fun(u0)
    J0 = np.empty((n, p))
    for j in range(p):
        du = np.zeros(p)
        du[j] = step if u0[j] + step <= hi[j] else -step
        J0[:, j] = (fun(u0 + du) - r0) / du[j]
    _check_rank(J0, names, "at the starting point")
    res = least_squares(fun, u0, bounds=(lo, hi), diff_step=step, x_scale=1.0, xtol=1e-10, ftol=1e-10)
    J = res.jac
    _check_rank(J, names, "at the fitted values")
    dof = n - p
    s2 = float(2 * res.cost / dof)
    cov_u = s2 * np.linalg.inv(J.T @ J)
    cov = cov_u * np.outer(scale, scale)
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    fitted = with_(res.x)
    _warn_at_bounds(names, res.x * scale)
    model = predict(fitted, meas)
    resid = (model - y) / denom
    return CalibrationResult(
        fitted,
        names,
        res.x * scale,
        se,
        corr,
        y.copy(),
        model,
        resid,
        float(np.sqrt(np.mean(resid**2))),
        int(res.nfev),
        str(res.message),
        meas,
    )
