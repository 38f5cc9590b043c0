"""Figures of grasp-state (ejection) maps and of the crawler draw-in band.

All draw on bare :class:`matplotlib.figure.Figure` objects (never pyplot), in the
house style of :mod:`analysis.plotting._style`; SI in, mm and degrees on the axes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ._style import (
    COLORS,
    MODE_COLORS,
    bare_subplots,
    house_style,
)


def grasp_state_figure(maps: Sequence[tuple[str, Any]], labels: Mapping[int, str], posture: tuple[int, int]):
    """Grasp-state (ejection) maps: stable fraction per posture, and the states at one posture.

    Parameters
    ----------
    maps : sequence of (str, GraspStateMap-like)
        Title and result with ``theta_M``, ``phi`` (rad), ``s_P``, ``s_D`` (fractions) and
        ``state`` of shape (n_theta, n_phi, n_sP, n_sD).
    labels : mapping of int to str
        State code -> name.
    posture : (int, int)
        Indices (theta_M, phi) of the posture whose contact map is drawn.
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    palette = {0: "#57b26f", 1: "#c0664a", 2: "#e7b84a", 3: "#7a3fa0"}
    codes = sorted(labels)
    cmap = ListedColormap([palette.get(c, "#9aa4b1") for c in codes])
    norm = BoundaryNorm(np.arange(len(codes) + 1) - 0.5, len(codes))
    with house_style():
        fig, axes = bare_subplots(
            len(maps),
            2,
            figsize=(9.5, 3.3 * len(maps)),
            squeeze=False,
            gridspec_kw={"width_ratios": [1.1, 1]},
        )
        for row, (title, m) in zip(axes, maps, strict=True):
            st = np.asarray(m.state)
            frac = (st == 0).mean(axis=(2, 3))
            thM, phi = np.degrees(np.asarray(m.theta_M)), np.degrees(np.asarray(m.phi))
            im = row[0].pcolormesh(phi, thM, frac, cmap="RdYlGn", vmin=0, vmax=1, shading="nearest")
            i, j = posture
            row[0].plot(phi[j], thM[i], "k+", ms=10, mew=1.6)
            row[0].set_xlabel("DP tilt past parallel phi (deg)")
            row[0].set_ylabel("MP flexion theta_M (deg)")
            row[0].set_title(f"{title}: share of contact pairs that hold", fontsize=9.5)
            row[0].grid(False)
            if np.all(frac >= 1.0):
                # Above or below the marked posture, never on it.
                high = (i + 0.5) / len(thM) > 0.5
                _all_hold_note(row[0], "every contact pair of every posture holds", 0.2 if high else 0.8)
            fig.colorbar(im, ax=row[0], fraction=0.05, pad=0.02, label="stable fraction")
            idx = np.vectorize(lambda v: codes.index(int(v)) if int(v) in codes else 0)(st[i, j])
            row[1].pcolormesh(
                100 * np.asarray(m.s_D), 100 * np.asarray(m.s_P), idx, cmap=cmap, norm=norm, shading="nearest"
            )
            row[1].set_xlabel("DP contact (% of the straight face from the IP)")
            row[1].set_ylabel("PP contact (% of l_P from the MP)")
            row[1].set_title(f"contacts at theta_M = {thM[i]:.0f} deg, phi = {phi[j]:.0f} deg", fontsize=9.5)
            row[1].grid(False)
            if np.all(st[i, j] == 0):
                _all_hold_note(row[1], "all contact pairs hold here")
        handles = [Patch(color=palette.get(c, "#9aa4b1"), label=labels[c]) for c in codes]
        axes[0][1].legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
        fig.tight_layout()
    return fig


def _all_hold_note(ax: Any, text: str, y: float = 0.5) -> None:
    """Say on a uniformly green map panel that the colour is the result (no data is missing)."""
    ax.text(
        0.5,
        y,
        text,
        transform=ax.transAxes,
        ha="center",
        va="center",
        fontsize=9,
        color=COLORS["ink"],
        bbox=dict(facecolor="white", edgecolor="none", alpha=0.85, pad=3),
    )


def crawler_band_figure(
    widths: np.ndarray,
    T_low: np.ndarray,
    T_high: np.ndarray,
    contact: np.ndarray | None,
    T_max: float,
    travel: np.ndarray | None = None,
    x_max: float | None = None,
):
    """The tension band in which the crawler draws a pinched object in, against object width.

    Parameters
    ----------
    widths : array_like, shape (n,)
        Object widths, m (plotted in mm).
    T_low, T_high : array_like, shape (n,)
        Tension at which drawing in starts and at which the slider reaches its end, N (inf: none).
    contact : array_like, shape (n,), optional
        Tension at which the closing fingers reach the width, N.
    T_max : float
        Maximum motor tension, N.
    travel : array_like, shape (n,), optional
        Belt advance reached by T_max, m (right panel, mm).
    x_max : float, optional
        Slider stroke, m (the most travel can be).
    """
    w = 1e3 * np.asarray(widths, dtype=float)
    lo = np.asarray(T_low, dtype=float)
    hi = np.minimum(np.asarray(T_high, dtype=float), T_max)
    ok = np.isfinite(lo) & (lo < hi)
    with house_style():
        fig, axes = bare_subplots(
            1,
            2 if travel is not None else 1,
            figsize=(10.0, 3.4),
            squeeze=False,
            gridspec_kw={"width_ratios": [1.5, 1] if travel is not None else [1]},
        )
        ax = axes[0][0]
        ax.fill_between(
            w,
            np.where(ok, lo, np.nan),
            np.where(ok, hi, np.nan),
            color=MODE_COLORS["b"],
            alpha=0.25,
            lw=0,
            label="crawler draws in",
        )
        ax.plot(w, np.where(np.isfinite(lo), lo, np.nan), color=COLORS["slider"], label="draw-in starts")
        ax.plot(
            w,
            np.where(np.isfinite(T_high), np.asarray(T_high, dtype=float), np.nan),
            color=COLORS["crawler"],
            ls="--",
            label="slider reaches its end",
        )
        if contact is not None:
            ax.plot(
                w,
                np.asarray(contact, dtype=float),
                color=COLORS["ref"],
                ls=":",
                label="fingers reach the object",
            )
        ax.axhline(T_max, color=COLORS["ink"], lw=1.0, label=f"T_max = {T_max:g} N")
        step = (w[1] - w[0]) if len(w) > 1 else 1.0
        for i in np.flatnonzero(~ok):
            ax.axvspan(w[i] - step / 2, w[i] + step / 2, color="#c0664a", alpha=0.12, lw=0)
        top = np.nanmax(np.r_[np.where(np.isfinite(T_high), T_high, np.nan), T_max])
        ax.set_ylim(0, 1.08 * top)
        ax.set_xlabel("object width (mm)")
        ax.set_ylabel("motor tension T_m (N)")
        ax.set_title("crawler draw-in band")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), fontsize=7.5, ncol=3)
        if travel is not None:
            a2 = axes[0][1]
            a2.plot(w, 1e3 * np.asarray(travel, dtype=float), color=COLORS["crawler"])
            if x_max is not None:
                a2.axhline(1e3 * x_max, color=COLORS["ref"], ls=":", label="slider stroke x_max")
                a2.legend(loc="lower right")
            a2.set_ylim(bottom=0)
            a2.set_xlabel("object width (mm)")
            a2.set_ylabel("belt travel by T_max (mm)")
            a2.set_title("crawler travel")
        fig.tight_layout()
    return fig
