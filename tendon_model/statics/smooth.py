"""The smooth parallel-grasp balance as one CasADi Function of the design vector.

:func:`casadi_statics` writes the balance of :func:`tendon_model.statics.parallel_grasp`
(free crawler, ``T_s = T_m``, the object centred, the DP vertical on its
stopper) in closed form over the compiled CasADi model
(:func:`tendon_model.compiled.casadi_functions`), together with the rest
aperture and the crawler's two mode-switch tensions. Everything is a smooth
expression of the eight optimized parameters, so its derivatives are exact:
the screening refinement (:func:`analysis.screening.refine`) climbs it with
IPOPT and the local sensitivity (:func:`analysis.sensitivity.local_sensitivity`)
takes its gradients.

What it leaves out, and :func:`~tendon_model.statics.parallel_grasp` does not:
the joint-range and aperture checks (``feasible``), the stopper check, and
transmission friction. Outside the closing branch (``|branch_c| >= 1``) the
forces are not defined; where a width is out of the MP range they are the
forces the posture would give, extrapolated.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from functools import lru_cache
from typing import Any

from ..design import OPTIMIZED, GripperDesign

__all__ = ["SMOOTH_OUTPUTS", "casadi_statics"]

#: Outputs of :func:`casadi_statics`, in order.
SMOOTH_OUTPUTS: tuple[str, ...] = (
    "grasp_forces",
    "branch_c",
    "aperture_rest",
    "T_switch_b",
    "T_switch_c",
    "switch_margin",
)


def casadi_statics(constants: Mapping[str, Any] | None = None, widths: Sequence[float] | None = None) -> Any:
    """The smooth quasi-static quantities of screening as one CasADi Function of the design vector.

    Built from the compiled CasADi model (:func:`tendon_model.compiled.casadi_functions`),
    so its derivatives are exact. Outputs, for the design vector ``x`` (8, SI,
    :data:`~tendon_model.design.OPTIMIZED` order):

    - ``grasp_forces``, shape (W,): parallel-grasp normal force at each width at
      ``T_max``, free crawler (``T_s = T_m``), N. With the DP vertical and its
      face at ``w/2``, ``f = (Q_M - Q_I) / (l_P sin(-alpha_P))``, the stopper
      reaction eliminated (the balance of :func:`tendon_model.statics.parallel_grasp`);
    - ``branch_c``, shape (W,): ``cos(alpha_P)`` of each width, dimensionless
      (the posture exists for ``|c| < 1``);
    - ``aperture_rest`` (m), ``T_switch_b`` and ``T_switch_c`` (N, unloaded
      crawler) and ``switch_margin = T_max - T_switch_c`` (N).

    Parameters
    ----------
    constants : mapping, optional
        Non-optimized design fields (SI), e.g. ``{"x_max": 0.015}`` (m); the
        paper's values otherwise.
    widths : sequence of float, optional
        Grasp widths, m; default :data:`tendon_model.statics.METRIC_WIDTHS`.

    Returns
    -------
    casadi.Function
        ``F(x=x)`` gives a dict keyed by :data:`SMOOTH_OUTPUTS`. Built once per
        ``(constants, widths)`` and cached.
    """
    if widths is None:
        from .widths import METRIC_WIDTHS

        widths = METRIC_WIDTHS
    key = tuple(sorted(dict(constants or {}).items()))
    return _casadi_statics_cached(key, tuple(float(w) for w in widths))


@lru_cache(maxsize=8)
def _casadi_statics_cached(constants: tuple[tuple[str, Any], ...], widths: tuple[float, ...]) -> Any:
    import casadi as ca

    from ..compiled import casadi_functions
    from ..symbolic import PARAM_NAMES

    base = GripperDesign.paper_optimum(**dict(constants))
    fixed = base.to_dict()
    x = ca.SX.sym("x", len(OPTIMIZED))
    v = {n: (x[OPTIMIZED.index(n)] if n in OPTIMIZED else fixed[n]) for n in PARAM_NAMES}
    p = ca.vertcat(*[v[n] for n in PARAM_NAMES])
    act = casadi_functions((base.literal_mp_spring, base.literal_stopper))["actuation_from_tensions"]
    T = v["T_max"]
    mp_ofs = v["theta_ofs"] if base.literal_mp_spring else v["theta_e_ofs"]
    forces, cs = [], []
    for w in widths:
        # the vertical DP's inner face at w/2 on the closing branch (PP below horizontal)
        c = (w / 2 - v["l_M"] / 2 + v["link_thickness"] / 2) / v["l_P"]
        a_P = -ca.acos(c)
        th_M = v["theta_ofs"] - math.pi / 2 - a_P
        th_I = v["theta_ofs"] - th_M
        tau = act(ca.vertcat(th_M, th_I, th_M, th_I, 0.0), T, T, p)
        # MP and IP balances minus each other: the stopper reaction and the common
        # stopper-spring torque cancel, leaving the MP extension spring
        dQ = tau[0] - tau[1] - v["k_e"] * (th_M + mp_ofs)
        forces.append(dQ / (v["l_P"] * ca.sin(-a_P)))
        cs.append(c)
    aperture = v["l_M"] + 2 * v["l_P"] * ca.cos(v["theta_ofs"] - math.pi / 2) - v["link_thickness"]
    t_b = v["T_pt"]
    t_c = v["T_pt"] + v["k_s"] * v["x_max"]
    outs = {
        "grasp_forces": ca.vertcat(*forces),
        "branch_c": ca.vertcat(*cs),
        "aperture_rest": aperture,
        "T_switch_b": t_b,
        "T_switch_c": t_c,
        "switch_margin": T - t_c,
    }
    return ca.Function("statics_smooth", [x], list(outs.values()), ["x"], list(outs))
