"""Figures of an Optuna study: score history, parameter importances, parameter effects.

All draw on bare :class:`matplotlib.figure.Figure` objects (never pyplot), in the
house style of :mod:`analysis.plotting._style`; SI in, mm and degrees on the axes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ._style import (
    COLORS,
    bare_subplots,
    house_style,
)


def history_figure(
    history: Mapping[str, np.ndarray], objects: Sequence[str] = (), title: str = "optimization history"
):
    """Per-object mean lift heights and the score of each trial, with the best score so far.

    Parameters
    ----------
    history : mapping
        ``number``, ``value`` (score, NaN for trials that did not complete), ``best_so_far`` and
        ``h_<object>_m`` (m) arrays, as :meth:`analysis.study.StudyRecord.history` gives.
    objects : sequence of str
        Objects whose ``h_<object>_m`` to draw.
    title : str
        Title of the upper panel.

    Returns
    -------
    matplotlib.figure.Figure
        Upper panel: mean lift height (m) per object against the trial number; lower
        panel: trial scores (eq. 11, dimensionless; log scale when they span over 20x)
        and the best score so far.
    """
    n = np.asarray(history["number"], dtype=float)
    v = np.asarray(history["value"], dtype=float)
    best = np.asarray(history["best_so_far"], dtype=float)
    import matplotlib

    tab10 = matplotlib.colormaps["tab10"]
    with house_style():
        fig, (a1, a2) = bare_subplots(2, 1, figsize=(8.0, 5.2), sharex=True)
        for k, o in enumerate(objects):
            h = np.asarray(history.get(f"h_{o}_m", np.full(n.shape, np.nan)), dtype=float)
            ok = np.isfinite(h) & np.isfinite(v)
            a1.plot(n[ok], h[ok], ".", ms=4, color=tab10(k % 10), label=o)
        a1.set_ylabel("mean lift height (m)")
        a1.set_title(title)
        if objects:
            a1.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7.5)
        ok = np.isfinite(v)
        a2.plot(n[ok], v[ok], "o", ms=3.5, color=COLORS["ref"], label="trial score")
        a2.step(n, best, where="post", color=COLORS["finger2"], lw=2.0, label="best so far")
        pos = v[ok][v[ok] > 0]
        if pos.size and pos.max() / pos.min() > 20:
            a2.set_yscale("log")
        a2.set_xlabel("trial number")
        a2.set_ylabel("score (eq. 11)")
        a2.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7.5)
        fig.tight_layout()
    return fig


def effects_figure(effects: Sequence[Mapping[str, Any]], title: str = "parameter effects on the score"):
    """Spearman rank correlations of the score with parameters and ratios, with their intervals.

    Parameters
    ----------
    effects : sequence of mapping
        Each with ``feature``, ``rho``, ``ci_low``, ``ci_high`` (dimensionless), as
        :func:`analysis.study.parameter_effects` gives; NaN correlations are left out.
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    eff = [e for e in effects if np.isfinite(e.get("rho", np.nan))][::-1]
    with house_style():
        fig, ax = bare_subplots(figsize=(6.4, 0.8 + 0.3 * max(len(eff), 1)))
        y = np.arange(len(eff))
        rho = np.array([e["rho"] for e in eff], dtype=float)
        lo = np.array([e.get("ci_low", np.nan) for e in eff], dtype=float)
        hi = np.array([e.get("ci_high", np.nan) for e in eff], dtype=float)
        err = np.vstack([np.nan_to_num(rho - lo), np.nan_to_num(hi - rho)])
        ax.errorbar(rho, y, xerr=err, fmt="o", color=COLORS["finger1"], capsize=3)
        ax.axvline(0.0, color="#59616d", lw=0.8)
        ax.set_yticks(y, [str(e["feature"]) for e in eff])
        ax.set_xlim(-1, 1)
        ax.set_xlabel("Spearman rho with the score (95 % bootstrap interval)")
        ax.set_title(title)
        fig.tight_layout()
    return fig


def importance_figure(importances: Mapping[str, float], title: str = "parameter importances (fANOVA)"):
    """Horizontal bars of parameter importances (fraction of explained variance).

    Parameters
    ----------
    importances : mapping of str to float
        Normalized importance (dimensionless, summing to 1) of each Optuna parameter.
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    items = sorted(importances.items(), key=lambda kv: kv[1])
    with house_style():
        fig, ax = bare_subplots(figsize=(6.0, 0.6 + 0.32 * max(len(items), 1)))
        ax.barh([k for k, _ in items], [v for _, v in items], color=COLORS["finger1"])
        ax.set_xlabel("importance (-)")
        ax.set_title(title)
        fig.tight_layout()
    return fig


def pareto_figure(
    points: np.ndarray,
    front: np.ndarray,
    numbers: Sequence[int],
    labels: Sequence[str],
    title: str = "Pareto front",
):
    """Two goals of every complete trial, the Pareto front joined and labelled with its trial numbers.

    Parameters
    ----------
    points : array, shape (N, 2)
        The two goals (both maximized) of the complete trials, in the units of ``labels``.
    front : array, shape (K, 2)
        The goals of the Pareto-front trials.
    numbers : sequence of int
        Trial number of each front point (for ``crawlergrip report --design trial:N``).
    labels : sequence of 2 str
        Axis labels with units.
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    fr = np.asarray(front, dtype=float).reshape(-1, 2)
    order = np.argsort(fr[:, 0]) if len(fr) else np.array([], dtype=int)
    with house_style():
        fig, ax = bare_subplots(figsize=(6.4, 4.4))
        ax.scatter(pts[:, 0], pts[:, 1], s=12, color="0.65", label="complete trials", zorder=1)
        if len(fr):
            ax.plot(
                fr[order, 0],
                fr[order, 1],
                "-o",
                color=COLORS["finger1"],
                ms=5,
                label="Pareto front",
                zorder=2,
            )
            for k in order:
                ax.annotate(
                    str(numbers[k]), fr[k], textcoords="offset points", xytext=(4, 4), fontsize=7, zorder=3
                )
        ax.set_xlabel(labels[0])
        ax.set_ylabel(labels[1])
        ax.set_title(title)
        ax.legend(loc="best", fontsize=8)
        fig.tight_layout()
    return fig
