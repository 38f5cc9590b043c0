"""The spring-loaded slider that terminates the tendon (paper eq. 2-6), as sympy expressions.

The tendon leaves the crawler and ends on a slider held back by a pretensioned
linear spring (rate ``k_s``, pretension ``T_pt``) and stopped at a stroke
``x_max``. The paper decouples the slider position from the tendon tension with
an imaginary stiff compliance ``K`` between the tendon end and the slider:
``x_t`` is where the hand state would put the tendon end, ``x_s`` where the
slider actually is, and the tendon tension on the slider side is the stretch of
``K``::

    x~_s = (K*x_t - T_pt) / (K + k_s)        force balance K*(x_t - x~_s) = k_s*x~_s + T_pt
    x_s  = clip(x~_s, 0, x_max)
    T~_s = K*(x_t - x_s)
    T_s  = max(T~_s, 0)                      a tendon cannot push

The three branches of ``x_s`` are the three grasp modes: (a) ``x_s = 0``, the
slider rests on its pretension and the crawler is still; (b) ``0 < x_s < x_max``,
the slider yields and the crawler pulls; (c) ``x_s = x_max``, the slider sits
on its end stop and the hand is a plain underactuated gripper.

Everything here is symbolic; :mod:`tendon_model.compiled` turns it into
NumPy and CasADi functions. The mode labels of an array of states come from
:func:`slider_mode`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import sympy as sp

__all__ = ["SliderExpressions", "slider_expressions", "slider_mode", "MODES"]

#: The mode labels, in the order of the paper's Fig. 3.
MODES: tuple[str, str, str] = ("a", "b", "c")


class SliderExpressions(NamedTuple):
    """Symbolic slider quantities, all in SI.

    Attributes
    ----------
    x_s_free : sympy.Expr
        Slider position without its stroke limits, ``x~_s``, m.
    x_s : sympy.Expr
        Slider position clipped to ``[0, x_max]`` (a Piecewise), m.
    T_s_free : sympy.Expr
        Stretch force of the imaginary compliance, ``T~_s``, N.
    T_s : sympy.Expr
        Slider-side tendon tension ``max(T~_s, 0)``, N, written as one flat
        Piecewise in ``x_t`` and ``x~_s`` (equal to the nested form).
    """

    x_s_free: sp.Expr
    x_s: sp.Expr
    T_s_free: sp.Expr
    T_s: sp.Expr


def slider_expressions(
    x_t: sp.Expr, K: sp.Expr, k_s: sp.Expr, T_pt: sp.Expr, x_max: sp.Expr
) -> SliderExpressions:
    """Eq. 2-6 of the paper for a given tendon-end displacement.

    Parameters
    ----------
    x_t : sympy.Expr
        Tendon-end displacement implied by the hand state, m.
    K : sympy.Expr
        Imaginary compliance between tendon and slider, N/m.
    k_s : sympy.Expr
        Slider spring rate, N/m.
    T_pt : sympy.Expr
        Slider spring pretension, N.
    x_max : sympy.Expr
        Slider stroke, m.

    Returns
    -------
    SliderExpressions
        ``x~_s``, ``x_s``, ``T~_s`` and ``T_s``. Piecewise branches are
        written as explicit conditions (not ``Max``/``Min``) so that sympy
        differentiates them branch by branch.
    """
    x_free = (K * x_t - T_pt) / (K + k_s)
    x_s = sp.Piecewise((0, x_free <= 0), (x_max, x_free >= x_max), (x_free, True))
    T_free = K * (x_t - x_s)
    # max(T~_s, 0) flattened into one Piecewise on x_t and x~_s, so that no
    # condition depends on another Piecewise (sympy's derivative of such nests
    # cannot be compiled). It is the same function: with x~_s > 0 the tendon end
    # is ahead of the slider by (k_s*x_t + T_pt)/(K + k_s) > 0, so T~_s > 0 in
    # modes b and c, and in mode a T~_s = K*x_t.
    T_s = sp.Piecewise(
        (0, x_t <= 0),
        (K * x_t, x_free <= 0),
        (K * (x_t - x_max), x_free >= x_max),
        (K * (x_t - x_free), True),
    )
    return SliderExpressions(x_free, x_s, T_free, T_s)


def slider_mode(x_s_free: np.ndarray, x_max: np.ndarray | float) -> np.ndarray:
    """Mode label of each state from the unclipped slider position.

    Parameters
    ----------
    x_s_free : array_like
        ``x~_s`` of eq. 4, m, any shape.
    x_max : array_like or float
        Slider stroke, m, broadcastable against ``x_s_free``.

    Returns
    -------
    numpy.ndarray of str, same shape
        ``"a"`` where ``x~_s <= 0``, ``"c"`` where ``x~_s >= x_max``, ``"b"`` between.
        The boundaries follow the Piecewise of :func:`slider_expressions`.
    """
    x = np.asarray(x_s_free, dtype=float)
    return np.where(x <= 0, "a", np.where(x >= x_max, "c", "b"))
