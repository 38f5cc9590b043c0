"""Figures of sensitivity results: local elasticities, Sobol indices, Morris screening.

All draw on bare :class:`matplotlib.figure.Figure` objects (never pyplot), in the
house style of :mod:`analysis.plotting._style`; SI in, mm and degrees on the axes.
One drawing routine for each kind: the results' ``.plot()`` (:func:`plot_local`,
:func:`plot_sobol`) and the report's figures (:func:`elasticity_figure`,
:func:`sobol_figure`) all draw through :func:`draw_elasticities` and
:func:`draw_sobol_bars`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ._style import COLORS, _axes, _pick, bare_subplots, house_style


def draw_elasticities(
    ax: Any,
    E: np.ndarray,
    metrics: Sequence[str],
    parameters: Sequence[str],
    title: str = "local elasticities",
) -> Any:
    """Heat map of elasticities d ln(metric) / d ln(parameter) on ``ax``, each cell labelled.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    E : array_like, shape (K, D)
        Dimensionless elasticities (NaN: blank). The colour scale is symmetric,
        clipped to the largest magnitude within [0.1, 5].
    metrics, parameters : sequence of str
        Row and column labels.
    title : str

    Returns
    -------
    matplotlib.axes.Axes
    """
    E = np.asarray(E, dtype=float)
    lim = float(np.nanmax(np.abs(E))) if np.any(np.isfinite(E)) else 1.0
    lim = min(max(lim, 0.1), 5.0)
    im = ax.imshow(np.clip(E, -lim, lim), cmap="RdBu_r", vmin=-lim, vmax=lim, aspect="auto")
    ax.set_xticks(range(len(parameters)), parameters, rotation=0)
    ax.set_yticks(range(len(metrics)), metrics)
    ax.grid(False)
    for i in range(E.shape[0]):
        for j in range(E.shape[1]):
            v = E[i, j]
            if np.isfinite(v):
                color = "white" if abs(v) > 0.6 * lim else COLORS["ink"]
                ax.text(j, i, f"{v:+.2f}", ha="center", va="center", fontsize=7.5, color=color)
    ax.set_title(title)
    ax.figure.colorbar(im, ax=ax, fraction=0.035, pad=0.02, label="elasticity (-)")
    return ax


def _elasticity_size(n_metrics: int, n_parameters: int) -> tuple[float, float]:
    return 1.1 + 0.72 * n_parameters, 0.9 + 0.42 * n_metrics


def elasticity_figure(table: Mapping[str, Mapping[str, float]], title: str = "local elasticities"):
    """Heat map of elasticities d ln(metric) / d ln(parameter), as a figure.

    Parameters
    ----------
    table : mapping metric -> (mapping parameter -> elasticity)
        Dimensionless elasticities.
    title : str

    Returns
    -------
    matplotlib.figure.Figure
    """
    metrics = list(table)
    params = list(dict.fromkeys(p for m in metrics for p in table[m]))
    E = np.array([[table[m].get(p, np.nan) for p in params] for m in metrics], dtype=float)
    with house_style():
        fig, ax = bare_subplots(figsize=_elasticity_size(len(metrics), len(params)))
        draw_elasticities(ax, E.reshape(len(metrics), len(params)), metrics, params, title)
        fig.tight_layout()
    return fig


def plot_local(result: Any, ax: Any = None) -> Any:
    """Heat map of the elasticities of a :class:`~analysis.sensitivity.LocalSensitivity`; returns the Axes."""
    with house_style():
        ax = _axes(ax, figsize=_elasticity_size(len(result.metrics), len(result.parameters)))
        return draw_elasticities(
            ax, result.elasticity, result.metrics, result.parameters, "local sensitivity"
        )


def draw_sobol_bars(
    ax: Any,
    parameters: Sequence[str],
    S1: np.ndarray,
    ST: np.ndarray,
    S1_conf: np.ndarray | None = None,
    ST_conf: np.ndarray | None = None,
    title: str = "",
    legend: bool = True,
) -> Any:
    """Grouped bars of first-order and total Sobol indices on ``ax``, with their intervals.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    parameters : sequence of str
    S1, ST : array_like, shape (D,)
        The indices, dimensionless (negative estimates drawn as 0).
    S1_conf, ST_conf : array_like, shape (D,), optional
        Half-widths of their confidence intervals (none drawn where all are NaN).
    title : str
    legend : bool

    Returns
    -------
    matplotlib.axes.Axes
    """
    s1, st = np.asarray(S1, dtype=float), np.asarray(ST, dtype=float)
    xx = np.arange(len(parameters))
    for dx, v, conf, color, label in (
        (-0.2, s1, S1_conf, COLORS["finger1"], "first order S1"),
        (0.2, st, ST_conf, COLORS["finger2"], "total ST"),
    ):
        c = None if conf is None else np.asarray(conf, dtype=float)
        err = None if c is None or not np.any(np.isfinite(c)) else np.nan_to_num(c)
        ax.bar(
            xx + dx,
            np.clip(v, 0, None),
            0.4,
            color=color,
            label=label,
            yerr=err,
            error_kw=dict(lw=0.8, capsize=1.5, ecolor="#59616d"),
        )
    ax.set_xticks(xx, parameters, rotation=60, fontsize=7.5)
    ax.set_ylim(0, max(1.0, float(np.nanmax(np.r_[st, s1, 0.0])) * 1.1))
    ax.set_title(title, fontsize=9)
    if legend:
        ax.legend(loc="upper right", fontsize=7.5)
    return ax


def sobol_figure(indices: Mapping[str, Mapping[str, tuple[float, ...]]], title: str = "Sobol indices"):
    """Grouped bars of first-order and total Sobol indices, one panel per metric.

    Parameters
    ----------
    indices : mapping metric -> (mapping parameter -> (S1, ST[, S1_conf, ST_conf]))
        Sobol indices and, optionally, the half-widths of their confidence intervals (dimensionless).
    title : str

    Returns
    -------
    matplotlib.figure.Figure
    """
    metrics = list(indices)
    ncol = min(3, max(len(metrics), 1))
    nrow = int(np.ceil(len(metrics) / ncol)) or 1
    with house_style():
        fig, axes = bare_subplots(nrow, ncol, figsize=(3.5 * ncol, 2.3 * nrow), squeeze=False)
        for k, m in enumerate(metrics):
            params = list(indices[m])
            col = [
                np.array([(*indices[m][p], np.nan, np.nan)[i] for p in params], dtype=float) for i in range(4)
            ]
            draw_sobol_bars(axes[k // ncol][k % ncol], params, *col, title=m, legend=k == 0)
        for k in range(len(metrics), nrow * ncol):
            axes[k // ncol][k % ncol].set_axis_off()
        fig.suptitle(title, fontsize=10.5, weight="bold")
        fig.tight_layout()
    return fig


def plot_sobol(result: Any, output: str | None = None, ax: Any = None) -> Any:
    """S1 and ST bars with their intervals for one output of a :class:`~analysis.sensitivity.SobolResult`.

    Returns the Axes (of a new bare figure unless ``ax`` is given).
    """
    k = _pick(result.outputs, output, "output")
    with house_style():
        ax = _axes(ax)
        title = f"Sobol indices of {result.outputs[k]} (N = {result.n_base})"
        return draw_sobol_bars(
            ax, result.parameters, result.S1[k], result.ST[k], result.S1_conf[k], result.ST_conf[k], title
        )


def plot_morris(result: Any, output: str | None = None, ax: Any = None) -> Any:
    """mu* against sigma, one labelled point per parameter, for one output of a Morris result."""
    k = _pick(result.outputs, output, "output")
    with house_style():
        ax = _axes(ax)
        ax.errorbar(result.mu_star[k], result.sigma[k], xerr=result.mu_star_conf[k], fmt="o", capsize=2)
        for j, p in enumerate(result.parameters):
            ax.annotate(
                p, (result.mu_star[k, j], result.sigma[k, j]), textcoords="offset points", xytext=(4, 4)
            )
        ax.set_xlabel("mu* (per full range)")
        ax.set_ylabel("sigma")
        ax.set_title(f"Morris screening of {result.outputs[k]} (r = {result.trajectories})")
    return ax
