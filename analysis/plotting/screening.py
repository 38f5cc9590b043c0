"""Figures of a screening table: two columns against each other, feasible designs coloured by objective.

All draw on bare :class:`matplotlib.figure.Figure` objects (never pyplot), in the
house style of :mod:`analysis.plotting._style`; SI in, mm and degrees on the axes.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tendon_model.errors import UnknownKeyError

from ._style import _axes


def _scaled(name: str, v: np.ndarray) -> tuple[np.ndarray, str]:
    """A column in the units of screening tables (mm, N/mm, N; see ``table_unit``) and its axis label."""
    from ..screening.io import table_unit

    u = table_unit(name)
    if u is None:
        return v, name
    return u[1] * v, f"{name} ({u[0].replace('_per_', '/')})"


def plot_screening(
    result: Any, x: str = "grasp_force_min", y: str = "draw_in_band_width", ax: Any = None
) -> Any:
    """Scatter of two columns of a screening table: infeasible grey, feasible coloured by objective.

    With ``y="objective"`` only feasible designs are drawn (the objective of the others is undefined).

    Parameters
    ----------
    result : ScreeningResult
    x, y : str
        Columns of ``result.to_dataframe()`` (SI; drawn in mm, N/mm and N).
    ax : matplotlib.axes.Axes, optional
        Default the axes of a new bare figure.

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax)
    df = result.to_dataframe()
    for c in (x, y):
        if c not in df.columns:
            raise UnknownKeyError("screening column", c, list(df.columns))
    feas = df["feasible"].to_numpy()
    xv, xl = _scaled(x, df[x].to_numpy(dtype=float))
    yv, yl = _scaled(y, df[y].to_numpy(dtype=float))
    if y != "objective" and x != "objective":
        ax.scatter(xv[~feas], yv[~feas], s=3, c="0.8", label=f"infeasible ({(~feas).sum()})", rasterized=True)
    sc = ax.scatter(
        xv[feas],
        yv[feas],
        s=4,
        c=df["objective"].to_numpy()[feas],
        cmap="viridis",
        label=f"feasible ({feas.sum()})",
        rasterized=True,
    )
    if feas.any():
        ax.figure.colorbar(sc, ax=ax, label="objective J")
    ax.set_xlabel(xl)
    ax.set_ylabel(yl)
    ax.legend(fontsize="small")
    ax.set_title(f"screening: {result.n} designs, seed {result.seed}")
    return ax
