"""The model's compiled functions by name: argument and output order, and the sympy expressions behind them.

The NumPy functions (:mod:`tendon_model.compiled`) and the CasADi functions
(:mod:`tendon_model.casadi_model`) are compiled from the same expressions,
:func:`function_exprs`, in the order of :data:`FUNCTION_SIGNATURES`.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from . import symbolic as sym
from .symbolic import DEFAULT_VARIANT, DQ, PARAM_NAMES, PARAMS, SIGMA, T_M, T_S, Q, Variant

__all__ = ["FUNCTION_SIGNATURES", "function_exprs", "function_key"]

#: Argument and output order of every compiled function (NumPy and CasADi alike).
FUNCTION_SIGNATURES: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "actuation_from_tensions": (("q", "T_m", "T_s", "p"), ("tau_M1", "tau_I1", "tau_M2", "tau_I2", "tau_c")),
    "actuation": (("q", "T_m", "p"), ("tau_M1", "tau_I1", "tau_M2", "tau_I2", "tau_c")),
    "slider": (("q", "p"), ("x_t", "x_s_free", "x_s", "T_s")),
    "passive": (("q", "dq", "p"), ("tau_M1", "tau_I1", "tau_M2", "tau_I2")),
    "joint": (("q", "dq", "T_m", "p"), ("tau_M1", "tau_I1", "tau_M2", "tau_I2", "tau_c")),
    "actuation_friction": (
        ("q", "T_m", "T_s", "sigma", "p"),
        ("tau_M1", "tau_I1", "tau_M2", "tau_I2", "tau_c"),
    ),
    "belt_factors": (("q", "sigma", "p"), ("a_m", "a_s")),
}

_VARIANT_FREE = frozenset(
    {"actuation_from_tensions", "actuation", "slider", "actuation_friction", "belt_factors"}
)


@lru_cache(maxsize=16)
def function_exprs(name: str, variant: Variant) -> tuple[tuple[sp.Symbol, ...], tuple[sp.Expr, ...]]:
    """The flat argument symbols and the output expressions of compiled function ``name``.

    Parameters
    ----------
    name : str
        A key of :data:`FUNCTION_SIGNATURES`, or ``"design_derivatives"``.
    variant : Variant
        The model variant (ignored by the variant-free functions, see :func:`function_key`).

    Returns
    -------
    (tuple of sympy.Symbol, tuple of sympy.Expr)
        The arguments in call order (state rad and m, rates rad/s, tensions N,
        the sliding direction, the design parameters in SI) and the outputs
        (torques N m, crawler force N, slider lengths m, tension factors 1).
    """
    if name == "actuation_from_tensions":
        return (*Q, T_M, T_S, *PARAMS), tuple(sym.actuation_from_tensions_exprs())
    if name == "actuation":
        return (*Q, T_M, *PARAMS), tuple(sym.actuation_exprs())
    if name == "slider":
        x_t, sl = sym.slider_exprs()
        return (*Q, *PARAMS), (x_t, sl.x_s_free, sl.x_s, sl.T_s)
    if name == "passive":
        return (*Q, *DQ, *PARAMS), tuple(sym.passive_torque_exprs(variant))
    if name == "joint":
        return (*Q, *DQ, T_M, *PARAMS), tuple(sym.joint_torque_exprs(variant))
    if name == "actuation_friction":
        return (*Q, T_M, T_S, SIGMA, *PARAMS), tuple(sym.actuation_friction_exprs())
    if name == "belt_factors":
        prof = sym.tension_profile(Q, (SIGMA,) * len(sym.tendon_path(Q)))
        return (*Q, SIGMA, *PARAMS), (prof["belt_motor"], prof["belt_slider"])
    if name == "design_derivatives":
        d = sym.design_derivative_exprs(variant)
        return (*Q, *DQ, T_M, *PARAMS), tuple(e for n in PARAM_NAMES for e in d[n])
    raise KeyError(name)


def function_key(name: str, variant: Variant) -> tuple[str, Variant]:
    """The cache key of compiled function ``name``: variant-free functions share the default variant."""
    return name, (DEFAULT_VARIANT if name in _VARIANT_FREE else Variant(*variant))
