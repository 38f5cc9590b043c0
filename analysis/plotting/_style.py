"""The house style of every figure crawlergrip draws, and the helpers that make bare figures.

Figures never go through pyplot: they do not appear in a notebook or a window by
themselves, and drawing them never switches the caller's backend. In a notebook,
show one by making it the cell's last expression (``result.plot().figure``) or
with ``IPython.display.display(fig)``. Colours follow one rule everywhere:
finger 1 (plain, right) blue, finger 2 (crawler, left) orange, the slider
green; slider mode bands (a) grey, (b) green, (c) red-brown.
"""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import contextmanager
from typing import Any

import numpy as np

from tendon_model.errors import UnknownKeyError

COLORS = {
    "finger1": "#1f5f9e",
    "finger2": "#d9731a",
    "slider": "#2e8b57",
    "crawler": "#7a3fa0",
    "ref": "#8c96a3",
    "ink": "#1d2430",
}
MODE_COLORS = {"a": "#9aa4b1", "b": "#57b26f", "c": "#c0664a"}
MODE_NAMES = {"a": "(a) parallel approach", "b": "(b) crawler pulls", "c": "(c) slider at end"}

_RC = {
    "font.size": 9.5,
    "axes.titlesize": 10.5,
    "axes.titleweight": "bold",
    "axes.labelsize": 9.5,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.grid": True,
    "grid.color": "#e3e7ec",
    "grid.linewidth": 0.7,
    "axes.edgecolor": "#59616d",
    "axes.axisbelow": True,
    "legend.fontsize": 8.5,
    "legend.frameon": False,
    "lines.linewidth": 1.8,
    "figure.dpi": 100,
    "savefig.dpi": 130,
}


def bare_subplots(*args: Any, figsize: tuple[float, float], **kw: Any):
    """``(figure, axes)`` on a bare :class:`matplotlib.figure.Figure` (no pyplot).

    Report figures never go through pyplot: they do not show up in a notebook or
    a window, and drawing them never switches the caller's backend.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    return fig, fig.subplots(*args, **kw)


def bare_figure(figsize: tuple[float, float]):
    """A bare figure, as :func:`bare_subplots`."""
    from matplotlib.figure import Figure

    return Figure(figsize=figsize)


@contextmanager
def house_style():
    """Context manager applying the report's matplotlib rc settings to figures made inside it."""
    import matplotlib

    with matplotlib.rc_context(_RC):
        yield


def empty_figure(message: str, size: tuple[float, float] = (7.0, 2.0)):
    """A placeholder figure carrying a message (used when a part has no data)."""
    with house_style():
        fig, ax = bare_subplots(figsize=size)
        ax.set_axis_off()
        ax.text(0.5, 0.5, message, ha="center", va="center", color=COLORS["ref"], wrap=True)
    return fig


def shade_modes(ax: Any, T: np.ndarray, modes: Sequence[str], label: bool = True) -> None:
    """Shade the spans of ``T`` where the slider mode is (a), (b) or (c).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Axes whose x axis is the tension ``T``.
    T : array_like, shape (n,)
        Increasing tensions, N.
    modes : sequence of str, shape (n,)
        Mode label ``"a"``, ``"b"`` or ``"c"`` at each tension.
    label : bool
        Write the mode letter at the top of each span (the y axis gets 16 % headroom for it).
    """
    T = np.asarray(T, dtype=float)
    modes = [str(m) for m in modes]
    if len(T) == 0:
        return
    if label:
        # Headroom above the curves for the mode letters, so no curve runs through them.
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi + 0.16 * (hi - lo))
    edges = np.concatenate([[T[0]], 0.5 * (T[1:] + T[:-1]), [T[-1]]])
    start = 0
    for i in range(1, len(T) + 1):
        if i == len(T) or modes[i] != modes[start]:
            m = modes[start]
            ax.axvspan(edges[start], edges[i], color=MODE_COLORS.get(m, "#dddddd"), alpha=0.13, lw=0)
            if label:
                ax.text(
                    0.5 * (edges[start] + edges[i]),
                    0.98,
                    f"({m})",
                    transform=ax.get_xaxis_transform(),
                    ha="center",
                    va="top",
                    fontsize=8,
                    color=MODE_COLORS.get(m, "#777"),
                    weight="bold",
                )
            start = i


def _axes(ax: Any, figsize: tuple[float, float] = (6.0, 4.0)) -> Any:
    """``ax`` itself, or the axes of a new bare, constrained-layout figure of ``figsize`` (inches)."""
    if ax is not None:
        return ax
    from matplotlib.figure import Figure

    return Figure(figsize=figsize, layout="constrained").subplots()


def _pick(names: list[str], output: str | None, what: str) -> int:
    if output is None:
        return 0
    if output not in names:
        raise UnknownKeyError(what, output, names)
    return names.index(output)
