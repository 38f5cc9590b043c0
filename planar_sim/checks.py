"""The trial's checks of a physical state, every ``check_every`` steps (:mod:`planar_sim.trial_loop`)."""

from __future__ import annotations

import math

from .engine import Engine

__all__ = ["check_state"]

_isfinite = math.isfinite


def check_state(
    ox: float,
    oy: float,
    vx: float,
    vy: float,
    max_v: float,
    mp_low: float,
    mp_over: float,
    ip_over: float,
    qM1: float,
    qI1: float,
    qM2: float,
    qI2: float,
    th: float,
    stop_tol: float,
    eng: Engine,
    max_gap: float,
    max_pen: float,
    *dq: float,
) -> tuple[str, float, float]:
    """Why the state is unphysical ("" if it is not), the largest pivot gap and the penetration.

    Pymunk units (mm, mm/s, rad, rad/s). ``(ox, oy)`` and ``(vx, vy)`` are the object's
    position and velocity, ``max_v`` the speed limit; ``mp_low`` is the lowest MP angle and
    ``mp_over``/``ip_over`` the largest overshoot of an MP/IP past its range since the start
    (rad), so a range stop overrun between two checks is caught; ``q*`` the joint angles and
    ``th`` the parallel-link stopper's angle, ``stop_tol`` the violation allowed (rad). The
    pivot gap and the object's depth below the ground come from the engine
    (:meth:`Engine.joint_gap` against ``max_gap``, :meth:`Engine.ground_penetration` against
    ``max_pen``, mm), and so does any reason of its own (:meth:`Engine.health`: a solver that
    reset its state); ``dq`` are the joint rates (rad/s).

    Returns
    -------
    (str, float, float)
        ``(reason, gap_mm, ground_penetration_mm)``.
    """
    if not all(map(_isfinite, (ox, oy, vx, vy, qM1, qI1, qM2, qI2, *dq))):
        return "NaN or infinite state", 0.0, 0.0
    gap, gap_reason = eng.joint_gap(max_gap)
    pen = eng.ground_penetration()
    sick = eng.health()
    if sick:
        return sick, gap, pen
    if vx * vx + vy * vy > max_v * max_v:
        return f"object speed {math.hypot(vx, vy) * 1e-3:.3g} m/s above the limit", gap, pen
    if max(map(abs, dq)) > 500.0:
        return "joint speed above 500 rad/s (runaway)", gap, pen
    if mp_low < -stop_tol:
        return f"MP stop violated by {-mp_low:.3g} rad", gap, pen
    if mp_over > stop_tol:
        return f"MP range stop violated by {mp_over:.3g} rad", gap, pen
    if ip_over > stop_tol:
        return f"IP range stop violated by {ip_over:.3g} rad", gap, pen
    if min(qM1 + qI1, qM2 + qI2) - th < -stop_tol:
        f = 1 if qM1 + qI1 <= qM2 + qI2 else 2
        return f"parallel-link stopper {f} violated by {th - min(qM1 + qI1, qM2 + qI2):.3g} rad", gap, pen
    if gap_reason:
        return gap_reason, gap, pen
    if pen > max_pen:
        return f"object {pen:.3g} mm into the ground", gap, pen
    return "", gap, pen
