"""Figures of design scores: lift heights per object and trial, coloured by outcome.

All draw on bare :class:`matplotlib.figure.Figure` objects (never pyplot), in the
house style of :mod:`analysis.plotting._style`; SI in, mm and degrees on the axes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ._style import (
    COLORS,
    _axes,
    bare_subplots,
    house_style,
)


def lift_heights_figure(
    heights: Mapping[str, Sequence[float]],
    outcomes: Mapping[str, Sequence[str]] | None,
    cap: float | None = None,
):
    """Per-object lift heights over seeds (dots) with their means (bars).

    Parameters
    ----------
    heights : mapping object name -> sequence of float
        Lift height of each seed's trial, m.
    outcomes : mapping object name -> sequence of str, optional
        How each trial ended; colours the dots.
    cap : float, optional
        The lift cap, m.
    """
    outcome_colors = {
        "power": COLORS["slider"],
        "pinch": COLORS["finger1"],
        "ejected": "#b8322a",
        "dropped": "#e0a526",
        "invalid": "#000000",
    }
    names = list(heights)
    with house_style():
        fig, ax = bare_subplots(figsize=(8.0, 3.4))
        seen = set()
        for i, n in enumerate(names):
            h = 1e3 * np.asarray(heights[n], dtype=float)  # drawn in mm, as everywhere a user reads it
            valid = h[np.isfinite(h)]
            ax.bar(i, valid.mean() if valid.size else 0, 0.6, color="#dfe5ec", edgecolor="#9aa4b1")
            jitter = np.linspace(-0.18, 0.18, len(h)) if len(h) > 1 else np.zeros(len(h))
            for j, v in enumerate(h):
                oc = str(outcomes[n][j]) if outcomes and j < len(outcomes.get(n, ())) else "trial"
                key = next((k for k in outcome_colors if k in oc.lower()), None)
                c = outcome_colors.get(key, COLORS["ink"])
                name = key or oc
                ax.plot(i + jitter[j], v, "o", ms=5, color=c, label=name if name not in seen else None)
                seen.add(key or oc)
        top = max(
            [
                1e3 * float(np.nanmax(np.asarray(v, dtype=float)))
                for v in heights.values()
                if np.any(np.isfinite(np.asarray(v, dtype=float)))
            ]
            or [0.0]
        )
        if cap is not None and top > 0.5 * 1e3 * cap:
            ax.axhline(1e3 * cap, color=COLORS["ref"], ls=":", lw=1.2, label=f"lift cap {1e3 * cap:g} mm")
        ax.set_ylim(bottom=0)
        ax.set_xticks(range(len(names)), names, rotation=0, fontsize=8)
        ax.set_ylabel("lift height h (mm)")
        ax.set_title("lift height per object over seeds (bar: mean)")
        ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
        fig.tight_layout()
    return fig


def plot_design_score(score: Any, ax: Any = None) -> Any:
    """Per-object mean lift height (bars, mm) and each trial (dots), coloured by outcome."""
    ax = _axes(ax)
    colours = {
        "power": "tab:green",
        "pinch": "tab:blue",
        "ejected": "tab:orange",
        "dropped": "tab:red",
        "invalid": "black",
    }
    for i, o in enumerate(score.objects):
        ax.bar(i, 1e3 * o.mean_valid_lift_height, color="0.85", edgecolor="0.5")
        for h, out in zip(o.lift_heights, o.outcomes, strict=True):
            ax.plot(
                i,
                0.0 if not np.isfinite(h) else 1e3 * h,
                "o",
                color=colours.get(out, "tab:gray"),
                ms=4,
                label=out,
            )
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles, strict=True))
    ax.legend(uniq.values(), uniq.keys(), fontsize="small")
    ax.set_xticks(range(len(score.objects)), [o.object for o in score.objects], rotation=30)
    ax.set_ylabel("lift height (mm)")
    s = score.score
    ax.set_title(f"score (eq. 11) = {s:.3f}" if np.isfinite(s) else f"invalid trials: {score.n_invalid}")
    return ax
