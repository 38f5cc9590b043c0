"""Figures of transmission friction: tension along the tendon path, grasp force with and without friction."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ._style import bare_subplots, house_style


def tension_decay_figure(paths: Sequence[tuple[str, Sequence[str], np.ndarray]], mus: Sequence[float]):
    """Tension along the tendon path (capstan decay ``exp(-mu_t * phi)``), one panel per posture.

    Parameters
    ----------
    paths : sequence of (str, sequence of str, array_like)
        Per posture: the panel title, the names of the routing points and their
        wrap angles (rad), in order from the motor to the slider.
    mus : sequence of float
        Capstan coefficients ``mu_t`` to draw (dimensionless).

    Returns
    -------
    matplotlib.figure.Figure
    """
    with house_style():
        fig, axes = bare_subplots(1, len(paths), figsize=(5.2 * len(paths), 3.6), squeeze=False)
        for ax, (title, names, w) in zip(axes[0], paths, strict=True):
            w = np.asarray(w, dtype=float)
            edges = np.concatenate([[0.0], np.cumsum(w)])
            phi = np.linspace(0.0, edges[-1], 400)
            for mu in mus:
                ax.plot(phi, np.exp(-mu * phi), label=f"mu_t = {mu:g}: slider {np.exp(-mu * edges[-1]):.2f}")
            for e in edges[1:-1]:
                ax.axvline(e, color="0.85", lw=0.6, zorder=0)
            mids = 0.5 * (edges[:-1] + edges[1:])
            for m, n, wi in zip(mids, names, w, strict=True):
                if wi > 0.05:
                    ax.text(m, 0.02, n, rotation=90, fontsize=6.5, ha="center", va="bottom", color="0.35")
            ax.set_xlim(0.0, edges[-1])
            ax.set_ylim(0.0, 1.3)
            ax.set_xlabel(f"wrap from the motor (rad); total {edges[-1]:.2f} rad")
            ax.set_ylabel("tension / T_m (1)")
            ax.set_title(title)
            ax.legend(loc="upper right")
        fig.tight_layout()
    return fig


def friction_grasp_figure(
    w: np.ndarray,
    f0: np.ndarray,
    f1: np.ndarray,
    label: str,
    T_max: float,
    measured: tuple[np.ndarray, np.ndarray, str] | None = None,
):
    """Parallel-grasp force against width, frictionless and with friction, with optional measurements.

    Parameters
    ----------
    w : array_like
        Object widths, m (plotted in mm).
    f0, f1 : array_like
        Grasp force without and with transmission friction, N.
    label : str
        Legend label of ``f1`` (the friction constants).
    T_max : float
        Motor tension of both curves, N.
    measured : (array_like, array_like, str), optional
        Measured widths (m), forces (N) and the source file's name.

    Returns
    -------
    matplotlib.figure.Figure
    """
    with house_style():
        fig, ax = bare_subplots(figsize=(6.4, 3.6))
        ax.plot(1e3 * w, f0, label="frictionless")
        ax.plot(1e3 * w, f1, label=label)
        if measured is not None:
            ax.plot(1e3 * measured[0], measured[1], "ko", ms=4, label=f"measured ({measured[2]})")
        ax.axhspan(20.0, max(20.0, float(np.nanmax(f0))) + 5.0, color="tab:green", alpha=0.07, lw=0)
        ax.set_xlabel("object width (mm)")
        ax.set_ylabel(f"parallel-grasp force at T_m = {T_max:.0f} N (N)")
        ax.set_ylim(0.0, None)
        ax.legend(loc="lower right")
        fig.tight_layout()
    return fig
