"""The two tendon runs and eq. 1 by virtual work (frictionless).

The motor-side run ``L_m(q)`` and the slider-side run ``x_t(q)`` are sums of
the pieces of :func:`~tendon_model.symbolic.routing.tendon_path`; virtual work
gives the generalized forces ``tau = -(dL_m/dq)^T T_m - (dx_t/dq)^T T_s``
(N m at the joints, N at the crawler), which
:func:`~tendon_model.symbolic.proofs.verify_actuation` shows equal to the
paper's printed eq. 1.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from ..slider import SliderExpressions, slider_expressions
from .routing import tendon_path
from .symbols import T_M, T_S, P, Q

__all__ = [
    "motor_run_length",
    "slider_run_displacement",
    "x_offset",
    "actuation_from_tensions_exprs",
    "actuation_paper_exprs",
    "slider_exprs",
    "actuation_exprs",
]


def motor_run_length(q: tuple[sp.Expr, ...] = Q) -> sp.Expr:
    """Length of the motor-side tendon run ``L_m(q)``, m (up to a constant).

    Finger 1 (no crawler): the MP is crossed by a direct run and by a pulley
    run, both on the flexion side; the IP by a direct run (flexing) and a
    pulley run on the extension side. Finger 2, outgoing pass: direct runs at
    its MP and IP. Then the tendon becomes the crawler: a belt displacement
    ``theta_c`` towards the palm pays tendon out of the motor side, ``-theta_c``.
    The sum of the ``"motor"`` pieces of :func:`tendon_path`, minus ``theta_c``.
    """
    return sum((pc.length for pc in tendon_path(q) if pc.side == "motor"), sp.S.Zero) - q[4]


def x_offset() -> sp.Expr:
    """``x_ofs`` making ``x_t = 0`` in the initial pose (theta_M = 0, theta_I = theta_ofs, theta_c = 0), m.

    Equals ``-r_I*theta_ofs``.
    """
    x0 = _x_t_without_offset((0, P["theta_ofs"], 0, P["theta_ofs"], 0))
    return sp.simplify(-x0)


def _x_t_without_offset(q: tuple[sp.Expr, ...]) -> sp.Expr:
    # Return pass on finger 2: the run comes back from the crawler over the IP
    # pulley (extension side: it pays out as the IP flexes) and the MP pulley
    # (flexion side: it takes in as the MP flexes), then ends at the slider.
    return q[4] + sum((pc.length for pc in tendon_path(q) if pc.side == "slider"), sp.S.Zero)


def slider_run_displacement(q: tuple[sp.Expr, ...] = Q) -> sp.Expr:
    """Tendon-end displacement at the slider ``x_t(q) = theta_c + r_I*theta_I2 - r_M*theta_M2 + x_ofs``, m."""
    return _x_t_without_offset(q) + x_offset()


def actuation_from_tensions_exprs(q: tuple[sp.Expr, ...] = Q) -> sp.Matrix:
    """Eq. 1 by virtual work: ``tau = -(dL_m/dq)^T T_m - (dx_t/dq)^T T_s``, shape (5, 1).

    Entries: (tau~_M1, tau~_I1, tau~_M2, tau~_I2) in N m and tau_c in N, as
    functions of ``q``, ``T_M`` and ``T_S``.
    """
    tau = _virtual_work_actuation()
    return tau.subs(dict(zip(Q, q, strict=True)), simultaneous=True) if tuple(q) != Q else tau


@lru_cache(maxsize=1)
def _virtual_work_actuation() -> sp.ImmutableMatrix:
    L = motor_run_length(Q)
    x_t = slider_run_displacement(Q)
    tau = sp.Matrix([-sp.diff(L, v) * T_M - sp.diff(x_t, v) * T_S for v in Q])
    return sp.ImmutableMatrix(tau.applyfunc(sp.simplify))


def actuation_paper_exprs(q: tuple[sp.Expr, ...] = Q) -> sp.Matrix:
    """Eq. 1 exactly as printed in the paper, shape (5, 1); for checking only."""
    qM1, qI1, qM2, qI2, _ = q
    R_M, R_I, r_I, r_M = P["R_M"], P["R_I"], P["r_I"], P["r_M"]
    a = lambda R, th: R * sp.sqrt(1 + sp.sin(th))  # noqa: E731
    return sp.Matrix(
        [
            (a(R_M, qM1) + r_M) * T_M,
            (a(R_I, qI1) - r_I) * T_M,
            a(R_M, qM2) * T_M + r_M * T_S,
            a(R_I, qI2) * T_M - r_I * T_S,
            T_M - T_S,
        ]
    )


def slider_exprs(q: tuple[sp.Expr, ...] = Q) -> tuple[sp.Expr, SliderExpressions]:
    """``x_t(q)`` and the slider quantities of eq. 2-6 for it (see :mod:`tendon_model.slider`)."""
    x_t = slider_run_displacement(q)
    return x_t, slider_expressions(x_t, P["K"], P["k_s"], P["T_pt"], P["x_max"])


def actuation_exprs(q: tuple[sp.Expr, ...] = Q) -> sp.Matrix:
    """Eq. 1 with ``T_s`` replaced by the slider model: functions of ``q`` and ``T_M``, shape (5, 1)."""
    _, sl = slider_exprs(q)
    return actuation_from_tensions_exprs(q).subs(T_S, sl.T_s)
