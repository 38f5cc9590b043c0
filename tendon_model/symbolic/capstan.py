"""Transmission friction: capstan friction along the tendon path and joint Coulomb friction.

The tension falls by ``exp(-mu_t*s*phi)`` across every wrap ``phi`` of
:func:`~tendon_model.symbolic.routing.tendon_path` that the tendon slides over
in direction ``s``. Quasi-statics give the whole tendon one direction
(:data:`~tendon_model.symbolic.symbols.SIGMA`); the simulator takes each
piece's direction smoothly from the tendon's speed there, with the smoothing
constants of :mod:`tendon_model.friction`.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from ..friction import V_EPS, W_EPS
from .routing import tendon_path
from .symbols import DQ, DTHETA_C, SIGMA, T_M, T_S, P, Q

__all__ = [
    "tension_profile",
    "actuation_friction_exprs",
    "sliding_velocities",
    "actuation_friction_dynamic_exprs",
    "joint_friction_exprs",
    "single_capstan",
]


def tension_profile(q: tuple[sp.Expr, ...], directions: tuple[sp.Expr, ...]) -> dict[str, sp.Expr]:
    """Capstan tension factors along the path for given sliding directions.

    The tension falls by ``exp(-mu_t*s*phi)`` across a wrap ``phi`` that the
    tendon slides over in direction ``s`` (``+1`` towards the motor). A piece
    acts on its joint with the tension half-way through its wrap: for a direct
    run that is exactly the chord's tension (between its two routing points);
    for a pulley it is the mean of the two ends to second order in ``mu_t*phi``.

    Parameters
    ----------
    q : tuple of sympy.Expr
        State.
    directions : tuple of sympy.Expr
        One sliding direction per piece of :func:`tendon_path` (in ``[-1, 1]``).

    Returns
    -------
    dict
        ``"factor"``: per piece, tension / ``T_m`` (motor side) or / ``T_s``
        (slider side) at the piece; ``"belt_motor"``: tension at the motor end
        of the crawler's contact face (after finger 2's IP direct run) per
        ``T_m``; ``"belt_slider"``: tension at its tip end (before the tip
        turn, seen from the slider) per ``T_s``. All dimensionless.
    """
    path = tendon_path(q)
    mu = P["mu_t"]
    if len(directions) != len(path):
        raise ValueError(f"need {len(path)} directions, got {len(directions)}")
    factor: list[sp.Expr] = [sp.S.One] * len(path)
    acc = sp.S.Zero
    i_tip = next(i for i, pc in enumerate(path) if pc.name == "crawler tip turn")
    for i, pc in enumerate(path[:i_tip]):
        factor[i] = sp.exp(-mu * (acc + directions[i] * pc.wrap / 2))
        acc += directions[i] * pc.wrap
    # The contact face follows finger 2's flexion-side direct run: its motor end carries the
    # tension after every motor-side wrap; the tip turn lies between the face and the slider.
    belt_motor = sp.exp(-mu * acc)
    acc = sp.S.Zero
    for i in range(len(path) - 1, i_tip, -1):
        pc = path[i]
        factor[i] = sp.exp(mu * (acc + directions[i] * pc.wrap / 2))
        acc += directions[i] * pc.wrap
    belt_slider = sp.exp(mu * (acc + directions[i_tip] * path[i_tip].wrap))
    return {"factor": factor, "belt_motor": belt_motor, "belt_slider": belt_slider}


def _friction_actuation(q: tuple[sp.Expr, ...], directions: tuple[sp.Expr, ...]) -> sp.Matrix:
    path = tendon_path(q)
    prof = tension_profile(q, directions)
    rows = []
    for v in q[:4]:
        t = sp.S.Zero
        for pc, f in zip(path, prof["factor"], strict=True):
            if pc.side == "crawler" or pc.length == 0:
                continue
            T = T_M if pc.side == "motor" else T_S
            t -= sp.diff(pc.length, v) * T * f
        rows.append(t)
    rows.append(T_M * prof["belt_motor"] - T_S * prof["belt_slider"])
    return sp.Matrix(rows)


@lru_cache(maxsize=1)
def actuation_friction_exprs() -> sp.ImmutableMatrix:
    """Eq. 1 with capstan friction, one sliding direction :data:`SIGMA` for the whole tendon, shape (5, 1).

    Functions of :data:`Q`, :data:`T_M` (at the motor), :data:`T_S` (at the
    slider), :data:`SIGMA` and :data:`PARAMS` (``mu_t`` among them). With
    ``mu_t = 0`` (or ``sigma = 0``) every factor is 1 and the rows are
    :func:`actuation_from_tensions_exprs`. Quasi-statics: ``sigma = +1``
    while the tension rises (the tendon slides towards the motor), ``-1``
    while it falls.
    """
    n = len(tendon_path(Q))
    return sp.ImmutableMatrix(_friction_actuation(Q, (SIGMA,) * n))


def sliding_velocities(q: tuple[sp.Expr, ...] = Q, dq: tuple[sp.Expr, ...] = DQ) -> list[sp.Expr]:
    """The tendon's speed over each piece of :func:`tendon_path`, towards the motor, m/s.

    The tendon is inextensible, so its speed changes along the path by the rate
    at which each piece's length changes. At the crawler it moves with the
    belt, :data:`DTHETA_C` (towards the palm = towards the motor). Going back
    towards the motor every motor-side piece of length ``l`` adds ``-dl/dt``;
    going on towards the slider every slider-side piece adds its ``d x_t``
    rate. Each piece is given the speed half-way along it.
    """
    path = tendon_path(q)
    rate = lambda e: sum((sp.diff(e, a) * b for a, b in zip(q[:4], dq, strict=True)), sp.S.Zero)  # noqa: E731
    u: list[sp.Expr] = [DTHETA_C] * len(path)
    i_tip = next(i for i, pc in enumerate(path) if pc.name == "crawler tip turn")
    acc = DTHETA_C
    for i in range(i_tip - 1, -1, -1):
        r = rate(path[i].length)
        u[i] = acc - r / 2
        acc = acc - r
    acc = DTHETA_C
    for i in range(i_tip + 1, len(path)):
        r = rate(path[i].length)
        u[i] = acc + r / 2
        acc = acc + r
    return u


@lru_cache(maxsize=1)
def actuation_friction_dynamic_exprs() -> tuple[sp.Expr, ...]:
    """Friction-aware eq. 1 for a simulator: sliding directions from the tendon's speed, smoothly.

    Each piece's direction is ``tanh(u / V_EPS)`` with ``u`` from
    :func:`sliding_velocities`, so it is a smooth function of the joint rates
    :data:`DQ` and the belt speed :data:`DTHETA_C`; the joints add Coulomb
    friction ``-tau_f*tanh(dtheta / W_EPS)``.

    Returns
    -------
    tuple of sympy.Expr
        ``(tau_M1, tau_I1, tau_M2, tau_I2, tau_c, a_m, a_s)``: the four joint
        torques (N m) including joint friction, the belt force (N), and the
        belt's tension factors ``a_m`` (contact-face tension per ``T_m``) and
        ``a_s`` (per ``T_s``), so that ``tau_c = a_m*T_m - a_s*T_s``.
    """
    u = sliding_velocities()
    dirs = tuple(sp.tanh(v / V_EPS) for v in u)
    tau = _friction_actuation(Q, dirs)
    prof = tension_profile(Q, dirs)
    jf = [-P["tau_f"] * sp.tanh(d / W_EPS) for d in DQ]
    return (*(tau[i] + jf[i] for i in range(4)), tau[4], prof["belt_motor"], prof["belt_slider"])


def joint_friction_exprs(direction: sp.Expr = SIGMA) -> sp.Matrix:
    """Coulomb joint friction for quasi-statics, N m, shape (4, 1), order (M1, I1, M2, I2).

    Along the loading path the MPs flex (``+direction``) while the IPs, held
    parallel by the stopper, extend (``theta_I = theta_ofs - theta_M``):
    friction ``-tau_f*direction`` on each MP and ``+tau_f*direction`` on each IP.
    """
    tf = P["tau_f"]
    return sp.Matrix([-tf * direction, tf * direction, -tf * direction, tf * direction])


def single_capstan(T_in: sp.Expr, mu: sp.Expr, phi: sp.Expr, direction: sp.Expr = 1) -> sp.Expr:
    """The capstan equation ``T_out = T_in*exp(-direction*mu*phi)``, N (for tests and docs)."""
    return T_in * sp.exp(-direction * mu * phi)
