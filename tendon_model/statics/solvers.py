"""Equilibrium of the two fingers with unilateral constraints (active sets), three backends.

Every problem is a :class:`~tendon_model.statics.problem.HandProblem` (the
forces, the nine unilateral constraints :data:`CONSTRAINTS` and the crawler
condition are defined in :mod:`tendon_model.statics.problem`, whose names are
importable from here too): at equilibrium::

    Q(z) + sum_i lambda_i * grad g_i(z) = 0,     g_i(z) >= 0,  lambda_i >= 0,  lambda_i * g_i(z) = 0

An *active set* fixes which constraints hold with equality; the equality
problem (a (4+C)x(4+C) KKT system: 4 force balances, C rows that are either
``g_i = 0`` or ``lambda_i = 0``) is solved, then constraints with a negative
multiplier are released and violated ones added, one change per problem and
round (violated range stops, bounds on single joints, are added together, their
joints put back on them, as long as the active gradients stay independent),
until the complementarity conditions hold.

Backends (argument ``solver``):

* ``"newton"`` (default): damped Newton on all problems at once (NumPy,
  vectorized over designs and tensions), forward-difference Jacobian;
* ``"scipy"``: :func:`scipy.optimize.root` (``hybr``) per problem;
* ``"casadi"``: a CasADi ``rootfinder`` (Newton) per problem, built from
  :func:`tendon_model.compiled.casadi_functions`; it does not model the
  finger-finger constraint (a problem that needs it raises).

Every result carries the residual and a ``converged`` flag.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .. import compiled, symbolic
from ..casadi_model import sympy_to_casadi
from ..errors import CrawlergripError, UnknownKeyError
from ._model import PairedBatch, joint_dim
from .problem import (
    CONSTRAINTS,
    CRAWLER_MODES,
    RANGE_CONSTRAINTS,
    HandProblem,
    constraint_names,
    constraints,
    hand_forces,
    initial_active_set,
)
from .problem import check_crawler as check_crawler
from .problem import full_state as full_state
from .problem import slider_tension as slider_tension

__all__ = [
    "CONSTRAINTS",
    "SOLVERS",
    "CRAWLER_MODES",
    "HandProblem",
    "Equilibrium",
    "solve_equilibrium",
    "hand_forces",
    "constraints",
    "continuation",
    "initial_active_set",
    "constraint_names",
    "RANGE_CONSTRAINTS",
]

#: The equilibrium backends (argument ``solver``), see the module notes.
SOLVERS: tuple[str, ...] = ("newton", "scipy", "casadi")

#: Residual tolerances: force balance (N m) and constraint rows (rad or m).
TOL_FORCE = 1e-9
TOL_CONSTRAINT = 1e-10
#: Multipliers (N m or N) and gaps (rad or m) smaller than these in magnitude count as zero.
TOL_LAMBDA = 1e-9
TOL_G = 1e-9


def check_solver(solver: str) -> str:
    """The name of an equilibrium solver, checked against :data:`SOLVERS`.

    Parameters
    ----------
    solver : {"newton", "scipy", "casadi"}
        Solver name.

    Returns
    -------
    str
        ``solver`` unchanged.

    Raises
    ------
    UnknownKeyError
        ``solver`` is not one of :data:`SOLVERS` (the message lists them).
    """
    if solver not in SOLVERS:
        raise UnknownKeyError("solver", solver, SOLVERS)
    return solver


@dataclass
class Equilibrium:
    """Solution of the constrained equilibrium at every problem.

    Attributes
    ----------
    z : numpy.ndarray, shape S + (4,)
        Joint angles, rad.
    lam : numpy.ndarray, shape S + (C,)
        Multipliers of :data:`CONSTRAINTS` (N m for the stops, N for the finger contact).
    active : numpy.ndarray of bool, shape S + (C,)
        Final active set.
    residual : numpy.ndarray, shape S
        Max-norm of the KKT residual (force rows N m, constraint rows rad or m).
    complementarity : numpy.ndarray, shape S
        Largest violation of ``lambda >= 0`` / ``g >= 0`` (same units).
    converged : numpy.ndarray of bool, shape S
    """

    z: np.ndarray
    lam: np.ndarray
    active: np.ndarray
    residual: np.ndarray
    complementarity: np.ndarray
    converged: np.ndarray


def _kkt_residual(pb: HandProblem, z: np.ndarray, lam: np.ndarray, active: np.ndarray):
    Q = hand_forces(pb, z)
    g, G = constraints(pb.db, z, pb.theta_c, pb.midline)
    r1 = Q + np.einsum("...ij,...i->...j", G, lam)
    r2 = np.where(active, g, lam)
    return r1, r2, g, G


def _newton(pb: HandProblem, z: np.ndarray, lam: np.ndarray, active: np.ndarray, max_iter: int = 40):
    """Damped Newton on the KKT system at a fixed active set, all problems at once."""
    eps = 1e-7
    stalled = np.zeros(z.shape[:-1], dtype=bool)
    for _ in range(max_iter):
        r1, r2, g, G = _kkt_residual(pb, z, lam, active)
        res = np.maximum(np.abs(r1).max(-1), np.abs(r2).max(-1))
        todo = (res > TOL_FORCE) & ~stalled
        if not todo.any():
            break
        # Forward differences of the force rows in z (lambda fixed), one stacked call.
        zs = z[..., None, :] + eps * np.eye(4)
        ext = _expand(pb, 4)
        Qp = hand_forces(ext, zs)
        gp, Gp = constraints(ext.db, zs, ext.theta_c, ext.midline)
        r1p = Qp + np.einsum("...kij,...i->...kj", Gp, lam)
        Jz = (r1p - r1[..., None, :]) / eps  # (..., k, j): d r1_j / d z_k
        shape = z.shape[:-1]
        C = lam.shape[-1]
        n = 4 + C
        A = np.zeros(shape + (n, n))
        A[..., :4, :4] = np.swapaxes(Jz, -1, -2)
        A[..., :4, 4:] = np.swapaxes(G, -1, -2)
        act_m = active[..., :, None]
        A[..., 4:, :4] = np.where(act_m, G, 0.0)
        A[..., 4:, 4:] = np.eye(C) * ~act_m
        rhs = -np.concatenate([r1, r2], axis=-1)
        try:
            step = np.linalg.solve(A, rhs[..., None])[..., 0]
        except np.linalg.LinAlgError:
            step = np.stack(
                [
                    np.linalg.lstsq(a, b, rcond=None)[0]
                    for a, b in zip(A.reshape(-1, n, n), rhs.reshape(-1, n), strict=True)
                ]
            ).reshape(rhs.shape)
        step = np.where(todo[..., None] & np.isfinite(step), step, 0.0)
        # Limit joint steps to 0.3 rad (the torque map is far from linear beyond).
        big = np.abs(step[..., :4]).max(-1, keepdims=True)
        step = step * np.minimum(1.0, 0.3 / np.maximum(big, 1e-300))
        alpha = np.ones(shape)
        for _ls in range(8):
            zn = z + alpha[..., None] * step[..., :4]
            ln = lam + alpha[..., None] * step[..., 4:]
            n1, n2, _, _ = _kkt_residual(pb, zn, ln, active)
            rn = np.maximum(np.abs(n1).max(-1), np.abs(n2).max(-1))
            ok = (rn < res) | ~todo | (alpha < 1e-2)
            if ok.all():
                break
            alpha = np.where(ok, alpha, alpha / 2)
        # A problem whose line search cannot reduce its residual is given up here (flagged
        # unconverged; the caller's continuation takes it), so it does not hold up the batch.
        stalled |= todo & (rn >= res)
        z, lam = zn, ln
    r1, r2, g, G = _kkt_residual(pb, z, lam, active)
    res = np.maximum(np.abs(r1).max(-1), np.abs(r2).max(-1))
    return z, lam, res, g


def _expand(pb: HandProblem, k: int) -> HandProblem:
    """The problem broadcast against one extra axis of length ``k`` before the component axis."""
    T = np.asarray(pb.T_m, dtype=float)[..., None]
    tc = np.asarray(pb.theta_c, dtype=float)
    tc = tc[..., None] if tc.ndim else tc
    return HandProblem(pb.db, T, pb.crawler, tc, pb.midline)


def _sub(pb: HandProblem, idx: tuple, shape: tuple[int, ...]) -> HandProblem:
    """The single problem at multi-index ``idx`` (first index is the design)."""
    db = pb.db.take(np.array([idx[0]]))
    T = np.broadcast_to(np.asarray(pb.T_m, dtype=float), shape)[idx].reshape(1)
    tc = np.broadcast_to(np.asarray(pb.theta_c, dtype=float), shape)[idx].reshape(1)
    return HandProblem(db, T, pb.crawler, tc, pb.midline)


def _scipy_inner(pb, z, lam, active):
    from scipy.optimize import root

    shape = z.shape[:-1]
    zo, lo = z.copy(), lam.copy()
    for idx in np.ndindex(*shape):
        sp_ = _sub(pb, idx, shape)
        a = active[idx][None]

        def fun(x, sp_=sp_, a=a):
            r1, r2, _, _ = _kkt_residual(sp_, x[None, :4], x[None, 4:], a)
            return np.concatenate([r1[0], r2[0]])

        sol = root(fun, np.concatenate([z[idx], lam[idx]]), method="hybr", options={"xtol": 1e-13})
        zo[idx], lo[idx] = sol.x[:4], sol.x[4:]
    r1, r2, g, _ = _kkt_residual(pb, zo, lo, active)
    return zo, lo, np.maximum(np.abs(r1).max(-1), np.abs(r2).max(-1)), g


@lru_cache(maxsize=4)
def _casadi_spring(variant: tuple[bool, bool]):
    import casadi as ca

    qs, ps = ca.SX.sym("q", 5), ca.SX.sym("p", len(symbolic.PARAMS))
    env = {
        **{s: qs[i] for i, s in enumerate(symbolic.Q)},
        **{s: 0.0 for s in symbolic.DQ},
        **{s: ps[i] for i, s in enumerate(symbolic.PARAMS)},
    }
    exprs = list(symbolic.passive_torque_exprs(symbolic.Variant(*variant), stopper=False))
    return ca.Function("springs", [qs, ps], [ca.vertcat(*sympy_to_casadi(exprs, env))])


def _casadi_inner(pb, z, lam, active):
    import casadi as ca

    cs, rs = pb.contact_slice, pb.range_slice
    if np.any(active[..., cs]) or pb.midline:
        raise CrawlergripError(
            "solver='casadi' does not model finger-finger contact; use 'newton' or 'scipy'"
        )
    fns = compiled.casadi_functions(compiled.variant_of(pb.db))
    spring = _casadi_spring(tuple(compiled.variant_of(pb.db)))
    shape = z.shape[:-1]
    zo, lo = z.copy(), lam.copy()
    x = ca.SX.sym("x", 12)
    Tm, tc, ps = ca.SX.sym("T_m"), ca.SX.sym("theta_c"), ca.SX.sym("p", len(symbolic.PARAMS))
    par_ = lambda name: ps[symbolic.PARAM_NAMES.index(name)]  # noqa: E731
    th, m_max, i_max = par_("theta_ofs"), par_("theta_M_max"), par_("theta_I_max")
    q = ca.vertcat(x[0:4], tc)
    sg = pb.db.sigma
    if pb.crawler == "free":
        bf = fns["belt_factors"](q, sg, ps)
        Ts = Tm * bf[0] / bf[1]
    else:
        Ts = fns["slider"](q, ps)[3]
    # Capstan friction (mu_t is an entry of p; with mu_t = 0 this is eq. 1) and joint friction.
    tf = par_("tau_f") * sg
    Qf = fns["actuation_friction"](q, Tm, Ts, sg, ps)[0:4] + spring(q, ps) + ca.vertcat(-tf, tf, -tf, tf)
    # The four stops, then the four range stops (the contact rows are left out).
    g = ca.vertcat(
        x[0], x[0] + x[1] - th, x[2], x[2] + x[3] - th, m_max - x[0], i_max - x[1], m_max - x[2], i_max - x[3]
    )
    G = ca.jacobian(g, x[0:4])
    r1 = Qf + G.T @ x[4:12]
    a_sym = ca.SX.sym("a", 8)
    r2 = a_sym * g + (1 - a_sym) * x[4:12]
    F = ca.Function("kkt", [x, ca.vertcat(Tm, tc, ps, a_sym)], [ca.vertcat(r1, r2)])
    rf = ca.rootfinder("rf", "newton", F, {"abstol": 1e-12, "max_iter": 100, "error_on_fail": False})
    Tb = np.broadcast_to(np.asarray(pb.T_m, dtype=float), shape)
    tcb = np.broadcast_to(np.asarray(pb.theta_c, dtype=float), shape)
    for idx in np.ndindex(*shape):
        p = compiled.design_vector(pb.db[idx[0]])
        # The slider's effective pretension T_pt + sigma*F_sl, as PairedBatch.column gives it.
        p[symbolic.PARAM_NAMES.index("T_pt")] = pb.db.column("T_pt", 1)[idx[0]]
        a_idx = np.concatenate([active[idx][:4], active[idx][rs]]).astype(float)
        par = np.concatenate([[Tb[idx], tcb[idx]], p, a_idx])
        sol = np.asarray(rf(np.concatenate([z[idx], lam[idx][:4], lam[idx][rs]]), par)).ravel()
        zo[idx], lo[idx][:4], lo[idx][cs], lo[idx][rs] = sol[:4], sol[4:8], 0.0, sol[8:12]
    r1, r2, g, _ = _kkt_residual(pb, zo, lo, active)
    return zo, lo, np.maximum(np.abs(r1).max(-1), np.abs(r2).max(-1)), g


_INNER: dict[str, Callable] = {"newton": _newton, "scipy": _scipy_inner, "casadi": _casadi_inner}


def solve_equilibrium(
    pb: HandProblem,
    z0: np.ndarray,
    active0: np.ndarray,
    solver: str = "newton",
    lam0: np.ndarray | None = None,
    max_rounds: int = 12,
    allowed: np.ndarray | None = None,
) -> Equilibrium:
    """Constrained equilibrium from an initial guess and active set.

    Parameters
    ----------
    pb : HandProblem
        Designs, tension and crawler condition.
    z0 : numpy.ndarray, shape (N,) + S' + (4,)
        Initial joint angles, rad.
    active0 : numpy.ndarray of bool, shape (N,) + S' + (C,)
        Initial active set (see :data:`CONSTRAINTS`).
    solver : {"newton", "scipy", "casadi"}
        Backend of the equality-constrained solve.
    lam0 : numpy.ndarray, optional
        Initial multipliers.
    max_rounds : int
        Active-set rounds before giving up (``converged=False``).
    allowed : numpy.ndarray of bool, shape (C,), optional
        Constraints that may ever become active (default all).

    Returns
    -------
    Equilibrium
    """
    check_solver(solver)
    inner = _INNER[solver]
    z = np.array(z0, dtype=float)
    active = np.array(active0, dtype=bool)
    C = pb.n_constraints
    if active.shape[-1] != C:
        raise CrawlergripError(f"active set must have {C} entries per problem, got {active.shape[-1]}")
    allowed = np.ones(C, dtype=bool) if allowed is None else np.asarray(allowed, dtype=bool)
    active &= allowed
    lam = np.zeros(z.shape[:-1] + (C,)) if lam0 is None else np.array(lam0, dtype=float)
    for _ in range(max_rounds):
        z, lam, res, g = inner(pb, z, lam, active)
        viol_lam = np.where(active, -lam, -np.inf)
        viol_g = np.where(~active & allowed, -g, -np.inf)
        worst_l, worst_g = viol_lam.max(-1), viol_g.max(-1)
        change_l = worst_l > TOL_LAMBDA
        change_g = (worst_g > TOL_G) & ~change_l
        if not (change_l.any() or change_g.any()):
            break
        il = np.argmax(viol_lam, axis=-1)
        ig = np.argmax(viol_g, axis=-1)
        flip = np.zeros_like(active)
        np.put_along_axis(flip, il[..., None], change_l[..., None], axis=-1)
        flipg = np.zeros_like(active)
        np.put_along_axis(flipg, ig[..., None], change_g[..., None], axis=-1)
        active = active ^ flip ^ flipg
        # The range stops bound single joints: the violated ones are added at once and their
        # joints put back on them, so an iterate that left the range needs no round per stop.
        rs = pb.range_slice
        over = ~active[..., rs] & allowed[rs] & (g[..., rs] < -TOL_G)
        if over.any():
            active = _add_range_stops(pb, z, active, over)
            z = np.where(over & active[..., rs], np.minimum(z, _range_bounds(pb.db, z)), z)
        lam = np.where(active, lam, 0.0)
    r1, r2, g, _ = _kkt_residual(pb, z, lam, active)
    res = np.maximum(np.abs(r1).max(-1), np.abs(r2).max(-1))
    comp = np.maximum(np.where(active, -lam, 0.0).max(-1), np.where(allowed, -g, 0.0).max(-1))
    conv = (res < 1e-7) & (comp < 1e-7) & np.all(np.isfinite(z), axis=-1)
    return Equilibrium(z, lam, active, res, comp, conv)


def _add_range_stops(pb: HandProblem, z: np.ndarray, active: np.ndarray, over: np.ndarray) -> np.ndarray:
    """Active set with the violated range stops ``over`` (shape ``S + (4,)``) added.

    Constraints that act only on joints the new stops lock are released first (they would
    be redundant), then the stops are added one at a time where the active gradients stay
    linearly independent, so the KKT matrix stays regular.
    """
    rs = pb.range_slice
    _, G = constraints(pb.db, z, pb.theta_c, pb.midline)
    locked = (active[..., rs] | over)[..., None, :]
    idle = np.all((np.abs(G) < 1e-14) | locked, axis=-1)
    idle[..., rs] = False
    active = active & ~idle
    for j in range(len(RANGE_CONSTRAINTS)):
        trial = active.copy()
        trial[..., rs.start + j] |= over[..., j]
        regular = np.linalg.matrix_rank(G * trial[..., None]) == trial.sum(-1)
        active = np.where((over[..., j] & regular)[..., None], trial, active)
    return active


def _range_bounds(db: PairedBatch, z: np.ndarray) -> np.ndarray:
    """Upper bounds ``(theta_M_max, theta_I_max, theta_M_max, theta_I_max)`` shaped like ``z``, rad."""
    nd = joint_dim(z)
    m_max, i_max = db.column("theta_M_max", nd), db.column("theta_I_max", nd)
    return np.stack(np.broadcast_arrays(m_max, i_max, m_max, i_max), axis=-1) * np.ones_like(z)


def continuation(pb: HandProblem, eq: Equilibrium, solver: str = "newton") -> Equilibrium:
    """Re-solve the problems that did not converge by continuation in the tension.

    Each failed problem ``(design i, tension T)`` is reached from the initial
    pose (``T = 0``, both stops active, an exact equilibrium) by a ramp of
    tensions, each step warm-started from the last, halving the step on failure.
    The state arrays must be ``(N, M)``; ``theta_c`` is held along the ramp.

    Returns
    -------
    Equilibrium
        ``eq`` with the failed entries replaced (still flagged if the ramp failed).
    """
    N, M = eq.z.shape[:2]
    T_all = np.broadcast_to(np.asarray(pb.T_m, dtype=float), (N, M))
    tc_all = np.broadcast_to(np.asarray(pb.theta_c, dtype=float), (N, M))
    z, lam, active = eq.z.copy(), eq.lam.copy(), eq.active.copy()
    res, comp, conv = eq.residual.copy(), eq.complementarity.copy(), eq.converged.copy()
    for i in np.unique(np.argwhere(~conv)[:, 0]):
        db1 = pb.db.take(np.array([i]))
        th = float(db1.theta_ofs[0])
        zc = np.array([[[0.0, th, 0.0, th]]])
        C = pb.n_constraints
        ac = initial_active_set((1, 1), C)
        lc = np.zeros((1, 1, C))
        T_cur = 0.0
        # Walk the failed tensions in increasing order, continuing from the last converged state.
        order = [j for j in np.argsort(T_all[i]) if not conv[i, j]]
        for j in order:
            T_goal, tc = float(T_all[i, j]), float(tc_all[i, j])
            if T_goal < T_cur:
                zc, ac, lc, T_cur = (
                    np.array([[[0.0, th, 0.0, th]]]),
                    initial_active_set((1, 1), C),
                    np.zeros((1, 1, C)),
                    0.0,
                )
            step = max(T_goal - T_cur, 1e-9)
            ok = True
            e = None
            while T_cur < T_goal:
                T_try = min(T_cur + step, T_goal)
                p1 = HandProblem(db1, np.array([[T_try]]), pb.crawler, np.array([[tc]]), pb.midline)
                e = solve_equilibrium(p1, zc, ac, solver=solver, lam0=lc)
                if e.converged.all():
                    zc, ac, lc, T_cur = e.z, e.active, e.lam, T_try
                    step *= 1.5
                else:
                    step /= 2
                    if step < 1e-7 * max(1.0, T_goal):
                        ok = False
                        break
            if e is None:
                p1 = HandProblem(db1, np.array([[T_goal]]), pb.crawler, np.array([[tc]]), pb.midline)
                e = solve_equilibrium(p1, zc, ac, solver=solver, lam0=lc)
            z[i, j], lam[i, j], active[i, j] = e.z[0, 0], e.lam[0, 0], e.active[0, 0]
            res[i, j], comp[i, j], conv[i, j] = (
                e.residual[0, 0],
                e.complementarity[0, 0],
                bool(e.converged[0, 0]) and ok,
            )
    return Equilibrium(z, lam, active, res, comp, conv)
