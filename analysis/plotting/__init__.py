"""Every figure of the package, drawn on bare matplotlib Figures (never pyplot).

One module per kind of result: :mod:`.statics` (the quasi-static model),
:mod:`.score` (design scores), :mod:`.screening`, :mod:`.sensitivity` and
:mod:`.study`; :mod:`._style` holds the house style. The result objects'
``.plot()`` methods, the design report and the command line all draw through
these functions. matplotlib is imported inside each function, on first use.

A figure is not shown by itself: in a notebook make it the cell's last
expression (``score.plot().figure``) or ``display`` it; elsewhere save it
(``fig.savefig("f.png")``).
"""

from __future__ import annotations

from ._style import (
    COLORS,
    MODE_COLORS,
    MODE_NAMES,
    bare_figure,
    bare_subplots,
    empty_figure,
    house_style,
    shade_modes,
)
from .friction import friction_grasp_figure, tension_decay_figure
from .grasp import crawler_band_figure, grasp_state_figure
from .score import lift_heights_figure, plot_design_score
from .screening import plot_screening
from .sensitivity import elasticity_figure, plot_local, plot_morris, plot_sobol, sobol_figure
from .statics import (
    closing_path_figure,
    closing_path_of,
    grasp_force_figure,
    grasp_force_of,
    mode_curve_figure,
    mode_curve_of,
    moment_arms_figure,
    statics_overview,
)
from .study import effects_figure, history_figure, importance_figure, pareto_figure

__all__ = [
    "COLORS",
    "MODE_COLORS",
    "MODE_NAMES",
    "bare_figure",
    "bare_subplots",
    "closing_path_figure",
    "closing_path_of",
    "grasp_force_of",
    "mode_curve_of",
    "statics_overview",
    "crawler_band_figure",
    "effects_figure",
    "elasticity_figure",
    "empty_figure",
    "friction_grasp_figure",
    "grasp_force_figure",
    "grasp_state_figure",
    "history_figure",
    "house_style",
    "importance_figure",
    "pareto_figure",
    "lift_heights_figure",
    "mode_curve_figure",
    "moment_arms_figure",
    "plot_design_score",
    "plot_local",
    "plot_morris",
    "plot_screening",
    "plot_sobol",
    "shade_modes",
    "sobol_figure",
    "tension_decay_figure",
]
