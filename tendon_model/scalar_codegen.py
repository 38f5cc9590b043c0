"""Plain-``math`` source code of the scalar model, generated from the symbolic source (sympy).

:mod:`tendon_model.scalar` binds one design's values into these functions for
a simulator's step loop and keeps their source in a disk cache; this module is
the only part of that path that needs sympy, and :mod:`tendon_model.scalar`
imports it only when the cache has no entry.
"""

from __future__ import annotations

import inspect
import types
from functools import lru_cache

import sympy as sp

from . import symbolic as sym
from .slider import slider_expressions
from .symbolic import DQ, DTHETA_C, PARAMS, T_M, T_S, Q, Variant

__all__ = ["math_template_source"]


@lru_cache(maxsize=32)
def _math_template(name: str, variant: Variant) -> types.FunctionType:
    """Plain-``math`` code of one scalar function, design parameters left as free names.

    Generated once per (function, variant); :func:`tendon_model.scalar.scalar_model` binds a design
    by giving the code a globals dict holding the parameter values, which costs
    microseconds instead of a sympy substitution and recompilation per design.
    """
    if name == "actuation":
        args, exprs = (*Q[:4], T_M, T_S), sym.actuation_from_tensions_exprs()
    elif name == "actuation_friction":
        args, exprs = (*Q[:4], *DQ, DTHETA_C, T_M, T_S), sym.actuation_friction_dynamic_exprs()
    elif name == "passive":
        args, exprs = (*Q[:4], *DQ), sym.passive_torque_exprs(variant, stopper=False)
    elif name == "x_t":
        args, exprs = (Q[2], Q[3], Q[4]), [sym.slider_run_displacement()]
    elif name == "slider":
        xs = sp.Symbol("x_t", real=True)
        sl = slider_expressions(xs, sym.P["K"], sym.P["k_s"], sym.P["T_pt"], sym.P["x_max"])
        args, exprs = (xs,), [sl.x_s, sl.T_s]
    elif name == "x_offset":
        args, exprs = (), [sym.x_offset()]
    else:  # pragma: no cover - internal names only
        raise KeyError(name)
    exprs = [sp.sympify(e) for e in exprs]
    free = set().union(*(e.free_symbols for e in exprs)) - set(args)
    unknown = sorted(str(s) for s in free if s not in set(PARAMS))
    if unknown:  # pragma: no cover - guards the symbolic source
        raise RuntimeError(f"scalar {name} has free symbols that are not design parameters: {unknown}")
    return sp.lambdify(tuple(args), tuple(exprs) if len(exprs) > 1 else exprs[0], modules="math", cse=True)


def math_template_source(name: str, variant: Variant | tuple[bool, bool]) -> str:
    """Python source of one scalar template (see :func:`_math_template`), for the disk cache.

    Parameters
    ----------
    name : str
        One of :data:`tendon_model.scalar.TEMPLATES`.
    variant : Variant or (bool, bool)
        The model variant.

    Returns
    -------
    str
        The code of one function ``_lambdifygenerated`` that uses only ``math``
        names and the design parameters as free (global) names.
    """

    return inspect.getsource(_math_template(name, Variant(*variant)))
