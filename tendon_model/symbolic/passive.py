"""Springs, parallel-link stopper and damping (eq. 7-10), and the net joint torques.

Also the design derivatives of the net torques, for sensitivity studies.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from .symbols import DEFAULT_VARIANT, DQ, PARAM_NAMES, PARAMS, P, Q, Variant
from .transmission import actuation_exprs

__all__ = [
    "stopper_coupling_expr",
    "passive_torque_exprs",
    "joint_torque_exprs",
    "design_derivative_exprs",
]


def stopper_coupling_expr(
    theta_M: sp.Expr, theta_I: sp.Expr, variant: Variant = DEFAULT_VARIANT, stopper: bool = True
) -> sp.Expr:
    """The coupling torque ``tau_p`` of the IP spring and parallel-link stopper, N m.

    ``theta~_I = theta_ofs - theta_M`` is the parallel limit. Above it
    (flexed beyond parallel) the pretensioned IP extension spring acts:
    ``-k_e*(theta_I - theta~_I + theta_e_ofs)``. Below it the stopper acts,
    as ``-K'*(theta_I - theta~_I)`` (resists extension past parallel), or as
    printed ``+K'*(theta_I - theta~_I)`` with ``variant.literal_stopper``.
    ``stopper=False`` returns the spring branch everywhere (for simulators
    that enforce the stop as a constraint).
    """
    k_e, th_e, K_stop = P["k_e"], P["theta_e_ofs"], P["K_stop"]
    dev = theta_I - (P["theta_ofs"] - theta_M)
    spring = -k_e * (dev + th_e)
    if not stopper:
        return spring
    stop = (K_stop if variant.literal_stopper else -K_stop) * dev
    return sp.Piecewise((spring, dev > 0), (stop, True))


def passive_torque_exprs(
    variant: Variant = DEFAULT_VARIANT,
    stopper: bool = True,
    q: tuple[sp.Expr, ...] = Q,
    dq: tuple[sp.Expr, ...] = DQ,
) -> sp.Matrix:
    """Springs, stopper and damping of eq. 7-10 for the four joints, N m, shape (4, 1).

    Order (M1, I1, M2, I2). Each finger: ``tau_I = tau_p - K''*dtheta_I``,
    ``tau_M = tau_p - k_e*(theta_M + theta_e_ofs) - K''*dtheta_M`` (the IP
    spring spans DP and parallel link, so ``tau_p`` loads the MP too);
    ``theta_ofs`` replaces ``theta_e_ofs`` in the MP term with
    ``variant.literal_mp_spring``.
    """
    k_e, K_d = P["k_e"], P["K_damp"]
    mp_ofs = P["theta_ofs"] if variant.literal_mp_spring else P["theta_e_ofs"]
    out = []
    for qM, qI, dM, dI in ((q[0], q[1], dq[0], dq[1]), (q[2], q[3], dq[2], dq[3])):
        tau_p = stopper_coupling_expr(qM, qI, variant, stopper)
        out += [tau_p - k_e * (qM + mp_ofs) - K_d * dM, tau_p - K_d * dI]
    return sp.Matrix(out)


def joint_torque_exprs(variant: Variant = DEFAULT_VARIANT) -> sp.Matrix:
    """Net torques of eq. 9-10 plus the crawler force: shape (5, 1), N m (joints) and N (crawler).

    Functions of ``Q``, ``DQ``, ``T_M`` and :data:`PARAMS`; ``T_s`` is the
    slider model's.
    """
    tau = actuation_exprs()
    pas = passive_torque_exprs(variant)
    return sp.Matrix([tau[i] + pas[i] for i in range(4)] + [tau[4]])


@lru_cache(maxsize=8)
def design_derivative_exprs(variant: Variant = DEFAULT_VARIANT) -> dict[str, sp.Matrix]:
    """``d(joint torques)/d(parameter)`` for every name in :data:`PARAM_NAMES`, each shape (5, 1).

    Piecewise branches differentiate branch by branch (the derivative at a
    switching surface is that of the branch selected there).
    """
    tau = joint_torque_exprs(variant)
    return {n: tau.diff(s) for n, s in zip(PARAM_NAMES, PARAMS, strict=True)}
