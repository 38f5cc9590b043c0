"""Figures of sensitivity results: local elasticities, Sobol indices, Morris screening.

All draw on bare :class:`matplotlib.figure.Figure` objects (never pyplot), in the
house style of :mod:`analysis.plotting._style`; SI in, mm and degrees on the axes.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ._style import (
    COLORS,
    _axes,
    _pick,
    bare_subplots,
    house_style,
)


def elasticity_figure(table: Mapping[str, Mapping[str, float]], title: str = "local elasticities"):
    """Heat map of elasticities d ln(metric) / d ln(parameter).

    Parameters
    ----------
    table : mapping metric -> (mapping parameter -> elasticity)
        Dimensionless elasticities.
    """
    metrics = list(table)
    params = list(dict.fromkeys(p for m in metrics for p in table[m]))
    E = np.array([[table[m].get(p, np.nan) for p in params] for m in metrics], dtype=float)
    lim = float(np.nanmax(np.abs(E))) if np.any(np.isfinite(E)) else 1.0
    lim = min(max(lim, 0.1), 5.0)
    with house_style():
        fig, ax = bare_subplots(figsize=(1.1 + 0.72 * len(params), 0.9 + 0.42 * len(metrics)))
        im = ax.imshow(np.clip(E, -lim, lim), cmap="RdBu_r", vmin=-lim, vmax=lim, aspect="auto")
        ax.set_xticks(range(len(params)), params, rotation=0)
        ax.set_yticks(range(len(metrics)), metrics)
        ax.grid(False)
        for i in range(len(metrics)):
            for j in range(len(params)):
                v = E[i, j]
                if np.isfinite(v):
                    ax.text(
                        j,
                        i,
                        f"{v:+.2f}",
                        ha="center",
                        va="center",
                        fontsize=7.5,
                        color="white" if abs(v) > 0.6 * lim else COLORS["ink"],
                    )
        ax.set_title(title)
        fig.colorbar(im, ax=ax, fraction=0.035, pad=0.02, label="elasticity (-)")
        fig.tight_layout()
    return fig


def sobol_figure(indices: Mapping[str, Mapping[str, tuple[float, ...]]], title: str = "Sobol indices"):
    """Grouped bars of first-order and total Sobol indices, one panel per metric.

    Parameters
    ----------
    indices : mapping metric -> (mapping parameter -> (S1, ST[, S1_conf, ST_conf]))
        Sobol indices and, optionally, the half-widths of their confidence intervals (dimensionless).
    """
    metrics = list(indices)
    ncol = min(3, max(len(metrics), 1))
    nrow = int(np.ceil(len(metrics) / ncol)) or 1
    with house_style():
        fig, axes = bare_subplots(nrow, ncol, figsize=(3.5 * ncol, 2.3 * nrow), squeeze=False)
        for k, m in enumerate(metrics):
            ax = axes[k // ncol][k % ncol]
            params = list(indices[m])
            s1 = np.array([indices[m][p][0] for p in params], dtype=float)
            st = np.array([indices[m][p][1] for p in params], dtype=float)
            xx = np.arange(len(params))
            conf = [
                np.array([indices[m][p][i] if len(indices[m][p]) > i else np.nan for p in params])
                for i in (2, 3)
            ]
            err = [None if not np.any(np.isfinite(c)) else np.nan_to_num(c) for c in conf]
            ax.bar(
                xx - 0.2,
                np.clip(s1, 0, None),
                0.4,
                color=COLORS["finger1"],
                label="first order S1",
                yerr=err[0],
                error_kw=dict(lw=0.8, capsize=1.5, ecolor="#59616d"),
            )
            ax.bar(
                xx + 0.2,
                np.clip(st, 0, None),
                0.4,
                color=COLORS["finger2"],
                label="total ST",
                yerr=err[1],
                error_kw=dict(lw=0.8, capsize=1.5, ecolor="#59616d"),
            )
            ax.set_xticks(xx, params, rotation=60, fontsize=7.5)
            ax.set_ylim(0, max(1.0, float(np.nanmax(np.r_[st, s1, 0.0])) * 1.1))
            ax.set_title(m, fontsize=9)
            if k == 0:
                ax.legend(loc="upper right", fontsize=7.5)
        for k in range(len(metrics), nrow * ncol):
            axes[k // ncol][k % ncol].set_axis_off()
        fig.suptitle(title, fontsize=10.5, weight="bold")
        fig.tight_layout()
    return fig


def plot_sobol(result: Any, output: str | None = None, ax: Any = None) -> Any:
    """S1 and ST bars with their confidence intervals for one output."""
    ax = _axes(ax)
    k = _pick(result.outputs, output, "output")
    d = np.arange(len(result.parameters))
    ax.bar(d - 0.2, result.S1[k], 0.4, yerr=result.S1_conf[k], label="first order S1", capsize=2)
    ax.bar(d + 0.2, result.ST[k], 0.4, yerr=result.ST_conf[k], label="total order ST", capsize=2)
    ax.set_xticks(d, result.parameters)
    ax.set_ylabel("Sobol index")
    ax.set_title(f"Sobol indices of {result.outputs[k]} (N = {result.n_base})")
    ax.legend(fontsize="small")
    return ax


def plot_morris(result: Any, output: str | None = None, ax: Any = None) -> Any:
    """mu* against sigma, one labelled point per parameter, for one output."""
    ax = _axes(ax)
    k = _pick(result.outputs, output, "output")
    ax.errorbar(result.mu_star[k], result.sigma[k], xerr=result.mu_star_conf[k], fmt="o", capsize=2)
    for j, p in enumerate(result.parameters):
        ax.annotate(p, (result.mu_star[k, j], result.sigma[k, j]), textcoords="offset points", xytext=(4, 4))
    ax.set_xlabel("mu* (per full range)")
    ax.set_ylabel("sigma")
    ax.set_title(f"Morris screening of {result.outputs[k]} (r = {result.trajectories})")
    return ax


def plot_local(result: Any, ax: Any = None) -> Any:
    """Heat map of the elasticities d ln m / d ln x (colour clipped to [-3, 3])."""
    ax = _axes(ax, figsize=(7.0, 0.35 * len(result.metrics) + 1.5))
    E = np.asarray(result.elasticity, dtype=float)
    im = ax.imshow(np.clip(E, -3, 3), cmap="RdBu_r", vmin=-3, vmax=3, aspect="auto")
    ax.set_xticks(range(len(result.parameters)), result.parameters)
    ax.set_yticks(range(len(result.metrics)), result.metrics)
    for i in range(E.shape[0]):
        for j in range(E.shape[1]):
            if np.isfinite(E[i, j]):
                ax.text(j, i, f"{E[i, j]:.2g}", ha="center", va="center", fontsize=6)
    ax.figure.colorbar(im, ax=ax, label="elasticity d ln m / d ln x")
    ax.set_title("local sensitivity")
    return ax
