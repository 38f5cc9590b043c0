"""CasADi functions of the model, translated from the same sympy expressions as the NumPy ones.

Their design input is the vector :func:`tendon_model.compiled.design_vector`
(the fields of :data:`~tendon_model.symbolic.PARAM_NAMES` in that order);
argument and output order as in :data:`~tendon_model.signatures.FUNCTION_SIGNATURES`.
CasADi is imported only when a function is built.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import lru_cache
from typing import Any

import sympy as sp

from .signatures import FUNCTION_SIGNATURES, function_exprs
from .symbolic import DEFAULT_VARIANT, DQ, PARAMS, SIGMA, T_M, T_S, Q, Variant

__all__ = ["casadi_functions", "sympy_to_casadi"]


def sympy_to_casadi(exprs: Sequence[sp.Expr], env: Mapping[sp.Symbol, Any]) -> list[Any]:
    """Translate sympy expressions to CasADi SX, sharing common subexpressions.

    Parameters
    ----------
    exprs : sequence of sympy.Expr
        The expressions (any units).
    env : mapping of sympy.Symbol to casadi.SX
        The CasADi value of every free symbol.

    Returns
    -------
    list of casadi.SX
        One per expression, same units.
    """
    import casadi as ca

    memo: dict[sp.Basic, Any] = dict(env)
    unary = {
        sp.sin: ca.sin,
        sp.cos: ca.cos,
        sp.tan: ca.tan,
        sp.exp: ca.exp,
        sp.log: ca.log,
        sp.Abs: ca.fabs,
        sp.sign: ca.sign,
    }

    def tr(e: sp.Basic) -> Any:
        if e in memo:
            return memo[e]
        if e.is_Number or e is sp.pi or e is sp.E:
            r = float(e)
        elif e is sp.true:
            r = 1.0
        elif e is sp.false:
            r = 0.0
        elif e.is_Add:
            r = tr(e.args[0])
            for a in e.args[1:]:
                r = r + tr(a)
        elif e.is_Mul:
            r = tr(e.args[0])
            for a in e.args[1:]:
                r = r * tr(a)
        elif e.is_Pow:
            b, x = e.args
            r = ca.sqrt(tr(b)) if x == sp.S.Half else tr(b) ** tr(x)
        elif e.func in unary:
            r = unary[e.func](tr(e.args[0]))
        elif isinstance(e, sp.Max):
            r = tr(e.args[0])
            for a in e.args[1:]:
                r = ca.fmax(r, tr(a))
        elif isinstance(e, sp.Min):
            r = tr(e.args[0])
            for a in e.args[1:]:
                r = ca.fmin(r, tr(a))
        elif isinstance(e, sp.Piecewise):
            r = tr(e.args[-1][0])
            if e.args[-1][1] is not sp.true:
                r = ca.if_else(tr(e.args[-1][1]), r, float("nan"))
            for val, cond in reversed(e.args[:-1]):
                r = ca.if_else(tr(cond), tr(val), r)
        elif isinstance(e, sp.ITE):
            r = ca.if_else(tr(e.args[0]), tr(e.args[1]), tr(e.args[2]))
        elif isinstance(e, sp.core.relational.Relational):
            a, b = tr(e.lhs), tr(e.rhs)
            r = {"<": a < b, "<=": a <= b, ">": a > b, ">=": a >= b, "==": a == b, "!=": a != b}[e.rel_op]
        elif isinstance(e, sp.And):
            r = ca.logic_and(*[tr(a) for a in e.args[:2]]) if len(e.args) == 2 else tr(sp.And(*e.args[:2]))
        elif isinstance(e, sp.Or):
            r = ca.logic_or(tr(e.args[0]), tr(sp.Or(*e.args[1:])) if len(e.args) > 2 else tr(e.args[1]))
        elif isinstance(e, sp.Not):
            r = ca.logic_not(tr(e.args[0]))
        else:
            raise NotImplementedError(f"no CasADi translation for {e.func.__name__}")
        memo[e] = r
        return r

    return [tr(e) for e in exprs]


@lru_cache(maxsize=8)
def casadi_functions(variant: Variant | tuple[bool, bool] = DEFAULT_VARIANT) -> dict[str, Any]:
    """CasADi Functions of the model, built from the same sympy expressions.

    Parameters
    ----------
    variant : Variant or (bool, bool)
        ``(literal_mp_spring, literal_stopper)``; see :func:`tendon_model.compiled.variant_of`.

    Returns
    -------
    dict of str to casadi.Function
        Keys and signatures (all inputs dense column vectors; ``p`` is
        :func:`tendon_model.compiled.design_vector`, length ``len(PARAM_NAMES)``):

        * ``"actuation_from_tensions"``: (q[5], T_m, T_s, p) -> tau[5]
        * ``"actuation"``: (q[5], T_m, p) -> tau[5]
        * ``"slider"``: (q[5], p) -> [x_t, x_s_free, x_s, T_s] (4)
        * ``"passive"``: (q[5], dq[4], p) -> tau[4]
        * ``"joint"``: (q[5], dq[4], T_m, p) -> tau[5]
        * ``"actuation_friction"``: (q[5], T_m, T_s, sigma, p) -> tau[5]
        * ``"belt_factors"``: (q[5], sigma, p) -> [a_m, a_s] (2)

        Units as in the NumPy functions.
    """
    import casadi as ca

    variant = Variant(*variant)
    qs, dqs = ca.SX.sym("q", 5), ca.SX.sym("dq", 4)
    Tm, Ts, ps = ca.SX.sym("T_m"), ca.SX.sym("T_s"), ca.SX.sym("p", len(PARAMS))
    sg = ca.SX.sym("sigma")
    env: dict[sp.Symbol, Any] = {T_M: Tm, T_S: Ts, SIGMA: sg}
    env.update({s: qs[i] for i, s in enumerate(Q)})
    env.update({s: dqs[i] for i, s in enumerate(DQ)})
    env.update({s: ps[i] for i, s in enumerate(PARAMS)})
    inputs = {"q": qs, "dq": dqs, "T_m": Tm, "T_s": Ts, "sigma": sg, "p": ps}
    out = {}
    for name, (ins, _outs) in FUNCTION_SIGNATURES.items():
        _, exprs = function_exprs(name, variant)
        res = ca.vertcat(*sympy_to_casadi(exprs, env))
        out[name] = ca.Function(name, [inputs[i] for i in ins], [res], list(ins), ["out"])
    return out
