"""Local sensitivity at one design: elasticities of the statics metrics, and the friction derivatives."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tendon_model.design import OPTIMIZED, GripperDesign
from tendon_model.errors import DesignError, UnknownKeyError
from tendon_model.statics.smooth import casadi_statics

from .._util import check_float, json_safe, versions
from .metrics import MetricFunction, metric_names

__all__ = [
    "DERIVATIVE_METHODS",
    "FRICTION_STEPS",
    "LocalSensitivity",
    "design_constants",
    "fd_gradient",
    "friction_sensitivity",
    "local_sensitivity",
    "symbolic_gradients",
]

#: How :func:`local_sensitivity` takes derivatives.
DERIVATIVE_METHODS: tuple[str, ...] = ("auto", "symbolic", "fd")


@dataclass
class LocalSensitivity:
    """Elasticities ``d ln m / d ln x`` of metrics at one design.

    Attributes
    ----------
    design : GripperDesign
    metrics : list of str
    parameters : list of str
    values : numpy.ndarray, shape (K,)
        The metrics at the design (SI).
    gradient : numpy.ndarray, shape (K, D)
        ``d m / d x`` (SI units of metric per SI unit of parameter).
    elasticity : numpy.ndarray, shape (K, D)
        ``(x / m) d m / d x``, dimensionless (NaN where it is not defined: see
        :attr:`notes`).
    method : list of str
        Per metric, ``"symbolic"`` or ``"fd"``.
    rel_step : float
        Relative finite-difference step, dimensionless.
    versions : dict
    """

    design: GripperDesign
    metrics: list[str]
    parameters: list[str]
    values: np.ndarray
    gradient: np.ndarray
    elasticity: np.ndarray
    method: list[str]
    rel_step: float
    versions: dict[str, str] = field(default_factory=dict)

    @property
    def notes(self) -> dict[str, str]:
        """Why a metric has no elasticities at this design, by metric name.

        A metric whose value is infinite (e.g. ``ip_flexion_onset_tension``
        when the IP never flexes), not a number or zero has no logarithmic
        derivative: ``"not defined (metric is infinite)"`` and so on. Metrics
        with elasticities are not listed.
        """
        out = {}
        for m, v in zip(self.metrics, np.asarray(self.values, dtype=float), strict=True):
            if np.isinf(v):
                out[m] = "not defined (metric is infinite)"
            elif np.isnan(v):
                out[m] = "not defined (metric is not a number)"
            elif v == 0:
                out[m] = "not defined (metric is zero)"
        return out

    def to_dataframe(self):
        """Elasticity matrix: metrics as rows, parameters as columns (NaN where :attr:`notes` says why)."""
        import pandas as pd

        return pd.DataFrame(self.elasticity, index=self.metrics, columns=self.parameters)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict; elasticities (and values) that are not defined are null, ``notes`` says why."""
        values = np.asarray(self.values, dtype=float)
        return json_safe(
            {
                "method": "local",
                "design": self.design.to_dict(),
                "metrics": self.metrics,
                "parameters": self.parameters,
                # a value without elasticities (infinite, say) is null here like them; notes says why
                "values": np.where(np.isfinite(values), values, np.nan),
                "elasticity": np.atleast_2d(self.elasticity),
                "gradient": np.atleast_2d(self.gradient),
                "notes": self.notes,
                "derivative_method": self.method,
                "rel_step": self.rel_step,
                "versions": self.versions,
            }
        )

    def plot(self, ax=None):
        """Heat map of the elasticities; returns the Axes."""
        from ..plotting import plot_local

        return plot_local(self, ax=ax)


def fd_gradient(
    f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, rel_step: float, valid: Callable[[np.ndarray], bool]
) -> np.ndarray:
    """Central differences of a vector function; second-order one-sided next to a bound.

    Parameters
    ----------
    f : callable
        ``X (M, D) -> Y (M, K)``.
    x : numpy.ndarray, shape (D,)
        The point (the parameters' units).
    rel_step : float
        Step relative to ``|x_j|`` (at least 1e-12 absolute), dimensionless.
    valid : callable
        ``x -> bool``: whether ``f`` may be evaluated there.

    Returns
    -------
    numpy.ndarray, shape (K, D)
        ``d f / d x``; NaN for a coordinate that can be stepped in neither direction.
    """
    f0 = f(x[None, :])[0]
    G = np.full((len(f0), len(x)), np.nan)
    for j in range(len(x)):
        h = rel_step * max(abs(x[j]), 1e-12)
        e = np.zeros_like(x)
        e[j] = h
        up, dn = valid(x + e), valid(x - e)
        if up and dn:
            F = f(np.stack([x + e, x - e]))
            G[:, j] = (F[0] - F[1]) / (2 * h)
        elif up and valid(x + 2 * e):
            F = f(np.stack([x + e, x + 2 * e]))
            G[:, j] = (-3 * f0 + 4 * F[0] - F[1]) / (2 * h)
        elif dn and valid(x - 2 * e):
            F = f(np.stack([x - e, x - 2 * e]))
            G[:, j] = (3 * f0 - 4 * F[0] + F[1]) / (2 * h)
    return G


def symbolic_gradients(
    design: GripperDesign, metrics: Sequence[str], values: Mapping[str, float]
) -> dict[str, np.ndarray]:
    """Exact gradients d m / d x (8,) of the metrics that have a CasADi form.

    The CasADi forms are those of :func:`tendon_model.statics.casadi_statics`
    (grasp forces, aperture, switch tensions). One is used for a metric only
    where its value agrees with the statics metric at this design (relative
    1e-7), i.e. where both describe the same quantity (every width graspable);
    elsewhere the metric falls back to finite differences.

    Parameters
    ----------
    design : GripperDesign
    metrics : sequence of str
        Metric names asked for.
    values : mapping of str to float
        The statics metrics at the design (SI), to compare with.

    Returns
    -------
    dict of str to numpy.ndarray, shape (8,)
        ``d m / d x`` (SI) of each metric that has an agreeing CasADi form.
    """
    import casadi as ca

    F = casadi_statics(design_constants(design))
    x = ca.SX.sym("x", 8)
    o = F(x=x)
    f = o["grasp_forces"]
    exprs = {
        "grasp_force_min": ca.mmin(f),
        "grasp_force_max": ca.mmax(f),
        "grasp_force_flatness": ca.mmin(f) / ca.mmax(f),
        "aperture_rest": o["aperture_rest"],
        "T_switch_b": o["T_switch_b"],
        "T_switch_c": o["T_switch_c"],
        "switch_margin": o["switch_margin"],
    }
    x0 = design.to_vector()
    c = np.asarray(F(x=x0)["branch_c"]).ravel()
    out = {}
    for m in metrics:
        if m not in exprs or m not in values:
            continue
        fn = ca.Function(m, [x], [exprs[m], ca.gradient(exprs[m], x)])
        val, grad = fn(x0)
        val = float(val)
        if m.startswith("grasp_force") and not np.all(np.abs(c) < 1):
            continue
        if abs(val - values[m]) <= 1e-7 * max(abs(values[m]), 1e-12):
            out[m] = np.asarray(grad, dtype=float).ravel()
    return out


def design_constants(design: GripperDesign) -> dict[str, Any]:
    """The non-optimized fields of ``design`` that differ from their defaults (SI)."""
    d = design.to_dict()
    defaults = {f.name: f.default for f in dataclasses.fields(GripperDesign)}
    return {k: v for k, v in d.items() if k not in OPTIMIZED and v != defaults[k]}


def local_sensitivity(
    design: GripperDesign,
    metrics: Sequence[str] | None = None,
    method: str = "auto",
    rel_step: float = 1e-5,
    metrics_fn: Callable | None = None,
) -> LocalSensitivity:
    """Elasticities of statics metrics w.r.t. the eight design parameters at ``design``.

    Finite differences are central, or one-sided and second order next to a
    bound such as the paper's ``r_I = R_I - delta``.

    Parameters
    ----------
    design : GripperDesign
    metrics : sequence of str, optional
        Default every non-flag metric.
    method : {"auto", "symbolic", "fd"}
        ``"fd"``: finite differences of :func:`tendon_model.statics.design_metrics`.
        ``"symbolic"``: exact CasADi derivatives (:func:`tendon_model.statics.casadi_statics`:
        grasp forces, aperture, switch tensions), an error for a metric without
        one. ``"auto"``: symbolic where available, finite differences for the rest.
    rel_step : float
        Relative step of the finite differences, in (0, 0.1].
    metrics_fn : callable, optional
        ``DesignBatch -> metrics`` (tests).

    Returns
    -------
    LocalSensitivity

    Raises
    ------
    ArgumentError
        ``rel_step`` out of range.
    UnknownKeyError
        An unknown method or metric, or with ``"symbolic"`` a metric without a CasADi form.
    """
    if method not in DERIVATIVE_METHODS:
        raise UnknownKeyError("derivative method", method, list(DERIVATIVE_METHODS))
    rel_step = check_float("rel_step", rel_step, 0.0, 0.1, lo_open=True)
    constants = design_constants(design)
    f = MetricFunction(tuple(metrics) if metrics is not None else None, tuple(constants.items()), metrics_fn)
    names = list(f.metrics)
    x = design.to_vector()

    def valid(v: np.ndarray) -> bool:
        try:
            GripperDesign.from_vector(v, **constants)
        except DesignError:
            return False
        return True

    values = f(x[None, :])[0]
    sym = symbolic_gradients(design, names, dict(zip(names, values, strict=True))) if method != "fd" else {}
    if method == "symbolic":
        missing = [m for m in names if m not in sym]
        if missing:
            raise UnknownKeyError("metric with a symbolic gradient", missing[0], sorted(sym))
    G = np.full((len(names), len(x)), np.nan)
    need_fd = [i for i, m in enumerate(names) if m not in sym]
    if need_fd:
        with np.errstate(invalid="ignore"):  # inf metrics (e.g. no IP flexion) give NaN gradients
            G_fd = fd_gradient(f, x, rel_step, valid)
        G[need_fd] = G_fd[need_fd]
    for i, m in enumerate(names):
        if m in sym:
            G[i] = sym[m]
    with np.errstate(divide="ignore", invalid="ignore"):
        E = G * x[None, :] / values[:, None]
    E[~np.isfinite(E)] = np.nan
    return LocalSensitivity(
        design=design,
        metrics=names,
        parameters=list(OPTIMIZED),
        values=values,
        gradient=G,
        elasticity=E,
        method=["symbolic" if m in sym else "fd" for m in names],
        rel_step=rel_step,
        versions=versions(),
    )


#: Forward-difference steps of :func:`friction_sensitivity` (SI): capstan coefficient, slider N, joint N m.
FRICTION_STEPS: dict[str, float] = {"mu_t": 0.01, "F_sl": 1.0, "tau_f": 0.005}


def friction_sensitivity(
    design: GripperDesign, metrics: Sequence[str] | None = None, steps: Mapping[str, float] | None = None
) -> dict[str, dict[str, float]]:
    """How far each transmission-friction constant moves the absolute statics metrics.

    Friction constants sit at 0 by default, where an elasticity is undefined, so
    this gives forward differences ``(m(c + h) - m(c)) / h`` per unit of the
    constant (``mu_t``: per 1; ``F_sl``: per N; ``tau_f``: per N m).

    Parameters
    ----------
    design : GripperDesign
        The design (its friction constants are the base point).
    metrics : sequence of str, optional
        Metric names (default: every non-flag metric).
    steps : mapping, optional
        Steps per constant, SI, each > 0 (default :data:`FRICTION_STEPS`).

    Returns
    -------
    dict
        ``{constant: {metric: derivative}}`` in metric units per constant unit
        (NaN where the metric is not finite on both sides, e.g. an infinite onset tension).

    Raises
    ------
    ArgumentError
        A step that is not a finite number > 0.
    UnknownKeyError
        A step for a constant that is not a friction constant.
    """
    from tendon_model.statics import design_metrics

    steps = dict(FRICTION_STEPS if steps is None else steps)
    for k, h in steps.items():
        if k not in FRICTION_STEPS:
            raise UnknownKeyError("friction constant", k, list(FRICTION_STEPS))
        check_float(k, h, 0.0, lo_open=True, what="step")
    names = list(metrics) if metrics is not None else metric_names()
    base = design_metrics(design)
    out: dict[str, dict[str, float]] = {}
    for k, h in steps.items():
        m = design_metrics(design.replace(**{k: getattr(design, k) + h}))
        out[k] = {n: float((m[n][0] - base[n][0]) / h) for n in names}
    return out
