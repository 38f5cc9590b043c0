"""Gradient refinement of screened designs: the smooth part of the objective climbed by IPOPT (CasADi)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tendon_model.design import DESIGN_SPACE, OPTIMIZED, GripperDesign
from tendon_model.statics.smooth import casadi_statics

from .._util import check_int
from .metrics import compute_metrics
from .rules import RULE_NAMES, FeasibilityRules, QuasiStaticObjective, apply_rules
from .sample import ScreeningResult

__all__ = ["RefinementResult", "refine", "smooth_objective"]


@dataclass
class RefinementResult:
    """Gradient refinement of screened designs (see :func:`refine`).

    Attributes
    ----------
    start, X : numpy.ndarray, shape (k, 8)
        Starting and refined design vectors (SI).
    J_smooth_start, J_smooth : numpy.ndarray, shape (k,)
        The smooth part of the objective (force and flatness terms) before and after, dimensionless.
    J_start, J : numpy.ndarray, shape (k,)
        The full objective from the statics metrics before and after (NaN if infeasible), dimensionless.
    failed : list of list of str
        Rules the refined design fails (by the full statics metrics).
    status : list of str
        IPOPT's return status per start.
    accepted : numpy.ndarray of bool, shape (k,)
        The refined design passes every rule and improves J.
    constants : dict
        Non-optimized design fields (SI).
    """

    start: np.ndarray
    X: np.ndarray
    J_smooth_start: np.ndarray
    J_smooth: np.ndarray
    J_start: np.ndarray
    J: np.ndarray
    failed: list[list[str]]
    status: list[str]
    accepted: np.ndarray
    constants: dict[str, Any] = field(default_factory=dict)

    def designs(self) -> list[GripperDesign]:
        """The better of start and refined design for each start, best full objective first."""
        best = np.where(self.accepted[:, None], self.X, self.start)
        Jb = np.where(self.accepted, self.J, self.J_start)
        return [GripperDesign.from_vector(best[i], **self.constants) for i in np.argsort(-Jb, kind="stable")]

    def to_dataframe(self):
        """One row per start: refined parameters (SI), objectives, status, accepted, failed rules."""
        import pandas as pd

        df = pd.DataFrame(self.X, columns=list(OPTIMIZED))
        df["J_smooth_start"] = self.J_smooth_start
        df["J_smooth"] = self.J_smooth
        df["J_start"] = self.J_start
        df["J"] = self.J
        df["status"] = self.status
        df["accepted"] = self.accepted
        df["failed"] = [";".join(f) for f in self.failed]
        return df


def smooth_objective(
    objective: QuasiStaticObjective | None = None, constants: Mapping[str, Any] | None = None
) -> Any:
    """CasADi Function ``x (8, SI) -> J_s``: the force and flatness terms of the objective.

    ``J_s = w_force * min_w f_w / F_ref + w_flat * min_w f_w / max_w f_w`` over
    the grasp widths (forces ``f_w`` in N from
    :func:`tendon_model.statics.casadi_statics`), dimensionless, with the exact
    (non-smooth) min and max; :func:`refine` optimizes the same quantity
    through an epigraph form, which is smooth.

    Parameters
    ----------
    objective : QuasiStaticObjective, optional
        Scale ``F_ref`` (N) and weights; default :class:`QuasiStaticObjective`.
    constants : mapping, optional
        Non-optimized design fields (SI).

    Returns
    -------
    casadi.Function
    """
    import casadi as ca

    obj = objective or QuasiStaticObjective()
    F = casadi_statics(constants)
    x = ca.SX.sym("x", 8)
    f = F(x=x)["grasp_forces"]
    fmin, fmax = ca.mmin(f), ca.mmax(f)
    return ca.Function("J_smooth", [x], [obj.w_force * fmin / obj.F_ref + obj.w_flat * fmin / fmax])


def _nlp_solver(rules: FeasibilityRules, obj: QuasiStaticObjective, constants: dict[str, Any], max_iter: int):
    """IPOPT on the epigraph form of :func:`refine`, and its constraint bounds ``(lbg, ubg)``."""
    import casadi as ca

    F = casadi_statics(constants)
    lo, hi = DESIGN_SPACE.lower, DESIGN_SPACE.upper
    u = ca.SX.sym("u", 8)
    t, s = ca.SX.sym("t"), ca.SX.sym("s")
    x = lo + u * (hi - lo)
    o = F(x=x)
    f = o["grasp_forces"]
    base = GripperDesign.paper_optimum(**constants)
    g = ca.vertcat(
        f - t,
        s - f,
        t - rules.min_grasp_force,
        o["aperture_rest"] - rules.max_object_width - rules.aperture_clearance,
        o["switch_margin"] - 1e-3,
        x[4] - base.delta - x[3],
    )
    J = obj.w_force * t / obj.F_ref + obj.w_flat * t / s
    nlp = {"x": ca.vertcat(u, t, s), "f": -J, "g": g}
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": int(max_iter)}
    return ca.nlpsol("refine", "ipopt", nlp, opts), np.zeros(g.shape[0]), np.full(g.shape[0], np.inf)


def refine(
    result: ScreeningResult,
    k: int = 3,
    rules: FeasibilityRules | None = None,
    objective: QuasiStaticObjective | None = None,
    max_iter: int = 100,
    metrics_fn: Callable | None = None,
) -> RefinementResult:
    """Climb the quasi-static objective by gradient (CasADi + IPOPT) from the best screened designs.

    The nonlinear program, in the unit cube of :data:`DESIGN_SPACE` (``x = lo + u (hi - lo)``)
    with two epigraph variables ``t`` (weakest force, N) and ``s`` (strongest force, N)::

        maximize    w_force * t / F_ref + w_flat * t / s
        subject to  t <= f_w(x) <= s          for every grasp width w
                    t >= min_grasp_force                      (rule grasp_force)
                    aperture_rest(x) >= max_width + clearance (rule aperture)
                    T_pt < T_pt + k_s x_max <= T_max - 1e-3 N (rule switch_range)
                    r_I <= R_I - delta,  0 <= u <= 1

    The forces, aperture and switch tensions come from
    :func:`tendon_model.statics.casadi_statics` with exact derivatives. The two
    rules without a smooth form, ``no_ejection`` and ``crawler_band``, and the
    objective's band and ejection terms are checked afterwards with the full
    statics metrics: a refined design is *accepted* only if it passes every
    rule and its full objective beats the start's.

    Parameters
    ----------
    result : ScreeningResult
        Screened designs; the ``k`` best feasible ones are the starts.
    k : int
        Number of starts (>= 0).
    rules, objective
        Default those recorded in ``result``.
    max_iter : int
        IPOPT iterations per start (>= 1).
    metrics_fn : callable, optional
        ``DesignBatch -> metrics`` for the final check.

    Returns
    -------
    RefinementResult
    """
    rules = rules or FeasibilityRules(**result.rules)
    obj = objective or QuasiStaticObjective(**result.objective_spec)
    max_iter = check_int("max_iter", max_iter, 1)
    constants = dict(result.constants)
    starts = np.array([d.to_vector() for d in result.top(k)]).reshape(-1, 8)
    F = casadi_statics(constants)
    lo, hi = DESIGN_SPACE.lower, DESIGN_SPACE.upper
    base = GripperDesign.paper_optimum(**constants)
    solver, lbg, ubg = _nlp_solver(rules, obj, constants, max_iter)
    Js = smooth_objective(obj, constants)
    X, st, Js0, Js1 = [], [], [], []
    for x0 in starts:
        f0 = np.asarray(F(x=x0)["grasp_forces"]).ravel()
        z0 = np.concatenate([DESIGN_SPACE.to_unit(x0[None, :])[0], [f0.min(), f0.max()]])
        z0[3] = (x0[3] - lo[3]) / (hi[3] - lo[3])  # the NLP uses r_I's static range
        sol = solver(
            x0=z0, lbx=np.r_[np.zeros(8), 0.0, 1e-6], ubx=np.r_[np.ones(8), np.inf, np.inf], lbg=lbg, ubg=ubg
        )
        uz = np.clip(np.asarray(sol["x"]).ravel()[:8], 0.0, 1.0)
        xr = lo + uz * (hi - lo)
        xr[3] = min(xr[3], xr[4] - base.delta)
        X.append(xr)
        st.append(str(solver.stats()["return_status"]))
        Js0.append(float(Js(x0)))
        Js1.append(float(Js(xr)))
    X = np.array(X).reshape(-1, 8)
    n0 = len(starts)
    if n0:
        ok, Jfull = apply_rules(
            rules, obj, compute_metrics(np.vstack([starts, X]), metrics_fn, constants), base.T_max
        )
    else:
        ok, Jfull = {}, np.zeros(0)
    failed = [[r for r in RULE_NAMES if not ok[r][n0 + i]] for i in range(n0)]
    J0, J1 = Jfull[:n0], Jfull[n0:]
    accepted = np.array(
        [
            not failed[i] and np.isfinite(J1[i]) and (not np.isfinite(J0[i]) or J1[i] > J0[i])
            for i in range(n0)
        ],
        dtype=bool,
    )
    return RefinementResult(
        start=starts,
        X=X,
        J_smooth_start=np.array(Js0),
        J_smooth=np.array(Js1),
        J_start=J0,
        J=J1,
        failed=failed,
        status=st,
        accepted=accepted,
        constants=constants,
    )
