"""Symbolic proofs of the derivation: the direct run's moment arm, eq. 1, the wrap angles."""

from __future__ import annotations

import sympy as sp

from .routing import direct_run_length, direct_run_moment_arm, direct_run_points
from .symbols import T_M, T_S, P, Q, theta_c, theta_I1, theta_I2, theta_M1, theta_M2
from .transmission import (
    actuation_from_tensions_exprs,
    actuation_paper_exprs,
    slider_run_displacement,
    x_offset,
)

__all__ = ["verify_direct_run", "verify_actuation", "verify_wraps"]


def verify_direct_run() -> dict[str, bool]:
    """Check the direct-run derivation symbolically.

    Returns
    -------
    dict of str to bool
        ``chord``: the signed length squared equals ``|A - B|^2``;
        ``chord_sign``: it is positive where the points have not yet met
        (``theta < pi/2``); ``arm_squared``: ``(-dL/dtheta)^2 - R^2*(1 + sin)``
        simplifies to 0; ``arm_sign``: ``-dL/dtheta > 0`` on
        ``(-pi/2, 3*pi/2)``, so the arm is ``+R*sqrt(1 + sin(theta))`` there;
        ``arm_extension``: the arm at ``theta = 0`` is ``R``.
    """
    R = sp.Symbol("R", positive=True)
    th = sp.Symbol("theta", real=True)
    A, B = direct_run_points(R, th)
    L = direct_run_length(R, th)
    arm = direct_run_moment_arm(R, th)
    d2 = (A - B).dot(A - B)
    dom = sp.Interval.open(-sp.pi / 2, 3 * sp.pi / 2)
    return {
        "chord": sp.simplify(sp.expand_trig(L**2 - d2)) == 0,
        "chord_sign": sp.solveset(L / R <= 0, th, sp.Interval.open(-sp.pi / 2, sp.pi / 2)) is sp.S.EmptySet,
        "arm_squared": sp.simplify(arm**2 - R**2 * (1 + sp.sin(th))) == 0,
        "arm_sign": sp.solveset(arm / R <= 0, th, dom) is sp.S.EmptySet,
        "arm_extension": sp.simplify(arm.subs(th, 0) - R) == 0,
    }


def verify_actuation() -> dict[str, bool]:
    """Check that the virtual-work actuation equals the paper's printed eq. 1.

    Returns
    -------
    dict of str to bool
        ``eq1``: every row of :func:`actuation_from_tensions_exprs` equals the
        printed row (the square-root rows via the direct-run identity, shown
        as ``simplify(derived**2 - printed**2) == 0`` for the ``T_m``
        coefficient, whose sign both share on the domain); ``T_s_column``: the
        ``T_s`` column is ``-grad x_t``; ``x_ofs``: ``x_t`` vanishes in the
        initial pose and ``x_ofs = -r_I*theta_ofs``.
    """
    derived = actuation_from_tensions_exprs()
    printed = actuation_paper_exprs()
    ok_rows = True
    for i in range(5):
        d_m, p_m = derived[i].coeff(T_M), printed[i].coeff(T_M)
        d_s, p_s = derived[i].coeff(T_S), printed[i].coeff(T_S)
        # The pulley part of the T_m coefficient is exact; the direct-run part
        # is compared through its square (the sign is settled by verify_direct_run).
        pulley = {0: P["r_M"], 1: -P["r_I"]}.get(i, 0)
        if i < 4:
            sq = sp.simplify(sp.expand_trig((d_m - pulley) ** 2 - (p_m - pulley) ** 2))
            ok_rows &= sq == 0
        else:
            ok_rows &= sp.simplify(d_m - p_m) == 0
        ok_rows &= sp.simplify(d_s - p_s) == 0
        ok_rows &= sp.simplify(derived[i] - d_m * T_M - d_s * T_S) == 0
    x_t = slider_run_displacement()
    grad = [-sp.diff(x_t, v) for v in Q]
    col = [derived[i].coeff(T_S) for i in range(5)]
    q0 = {theta_M1: 0, theta_M2: 0, theta_I1: P["theta_ofs"], theta_I2: P["theta_ofs"], theta_c: 0}
    return {
        "eq1": bool(ok_rows),
        "T_s_column": all(sp.simplify(a - b) == 0 for a, b in zip(col, grad, strict=True)),
        "x_ofs": sp.simplify(x_t.subs(q0)) == 0 and sp.simplify(x_offset() + P["r_I"] * P["theta_ofs"]) == 0,
    }


def verify_wraps() -> dict[str, bool]:
    """Check the wrap angle of a direct run from its routing points (sympy).

    Returns
    -------
    dict of str to bool
        ``at_A``, ``at_B``: the turn of the tendon's direction at routing point
        ``A`` (arriving along the proximal link, direction ``(0, -1)`` in the
        joint frame) and at ``B`` (leaving along the distal link,
        ``(sin theta, -cos theta)``) has cosine ``cos(theta/2)``: shown as
        ``(d . c)^2 - cos(theta/2)^2 |c|^2 == 0`` with ``c = B - A`` (symbolic),
        and ``d . c > 0`` for ``0 < theta < pi/2`` (``solveset`` of ``<= 0`` is
        empty there). So the run wraps ``theta/2 + theta/2 = theta``.
    """
    R = sp.Symbol("R", positive=True)
    th = sp.Symbol("theta", real=True)
    A, B = direct_run_points(R, th)
    c = B - A
    n2 = c.dot(c)
    out = {}
    for key, dot in (
        ("at_A", sp.Matrix([0, -1]).dot(c)),
        ("at_B", c.dot(sp.Matrix([sp.sin(th), -sp.cos(th)]))),
    ):
        sq = sp.simplify(sp.expand_trig(dot**2 - sp.cos(th / 2) ** 2 * n2)) == 0
        pos = sp.solveset(sp.simplify(dot / R) <= 0, th, sp.Interval.open(0, sp.pi / 2)) is sp.S.EmptySet
        out[key] = bool(sq and pos)
    return out
