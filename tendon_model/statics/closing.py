"""Free closing: the hand closing in the air as the motor tension rises.

With nothing touching the fingers the crawler belt is free (massless and
frictionless), so its force balance ``tau_c = T_m - T_s = 0`` gives
``T_s = T_m`` in every slider mode: both fingers receive identical torques and
close as mirror images. The slider sits where its spring balances ``T_m``::

    x_s = clip((T_m - T_pt) / k_s, 0, x_max),     x_t = x_s + T_s / K

(the imaginary compliance ``K`` only adds ``T_s/K``), and the belt position
``theta_c`` follows from ``x_t = theta_c + r_I*theta_I2 - r_M*theta_M2 + x_ofs``.

Closing runs through three phases, each an active set of
:mod:`tendon_model.statics.solvers`:

1. both stops hold (MP on its hard stop, DP on the parallel-link stopper);
2. the *parallel path*: the MP flexes, the stopper holds the DP vertical.
   With ``theta_I = theta_ofs - theta_M`` the two joint balances reduce to
   the 1-D equation ``tau~_M - tau~_I + (spring_M - spring_I) = 0`` (the
   multiplier ``lambda_s = -(tau~_I + spring_I)`` is eliminated), which is
   linear in the tension, so the path is parametrized by ``theta_M``:
   ``T(theta_M) = -(spring_M - spring_I) / (a_M - a_I)`` with ``a`` the moment
   arms per newton. Where ``T(theta_M)`` is not monotonic the hand snaps
   through; the path follows its running maximum (:mod:`.parallel`, whose
   names are importable from here too);
3. either the stopper releases (``lambda_s`` reaches 0: the IP flexes and the
   DP tilts inwards), or the DPs meet face to face (the finger-finger
   constraint becomes active) and closing ends, or the MP reaches the end of
   its range, ``theta_M_max``, before the DPs meet: the parallel path ends on
   the MP range stop ("mp_limit") at ``min(theta_meet, theta_M_max)``.

The joint ranges (:func:`tendon_model.kinematics.in_joint_range`, the same
as the simulator's limit joints) are stops of the active sets like the MP hard
stop at 0: after the stopper releases, an MP that reaches ``theta_M_max`` or an
IP that reaches ``theta_I_max`` rests on its range stop and the reaction is
reported (``lambda_mp_max``, ``lambda_ip_max``).

Early in phase 2 (``alpha_P > 0``) MP flexion swings the DP *outwards*: the
aperture first grows to ``l_M + 2*l_P - t`` at ``theta_M = theta_ofs - pi/2``
while the tips drop; :class:`FreeClosingResult` reports both.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .. import kinematics
from ..design import DesignBatch, GripperDesign
from ..errors import CrawlergripError
from ._model import PairedBatch, act, as_paired, free_tension, slider, springs
from .parallel import (
    PATH_END_STATES,
    ParallelPath,
    parallel_path,
    parallel_posture,
    theta_meet,
    theta_parallel_end,
)
from .problem import CONSTRAINTS, HandProblem, constraints
from .solvers import check_solver, continuation, solve_equilibrium

__all__ = [
    "ParallelPath",
    "FreeClosingResult",
    "parallel_path",
    "free_closing",
    "parallel_posture",
    "TIP_CLEARANCE",
    "theta_meet",
    "posture_in_range",
    "free_slider",
    "theta_parallel_end",
    "PATH_END_STATES",
]


#: Initial height of the lowest fingertip above the ground, m (the paper's 1 mm margin).
TIP_CLEARANCE = 1e-3


def _slider_at(db: PairedBatch, x_t: np.ndarray):
    """Slider state at tendon-end displacements ``x_t`` (shape ``(N,) + S'``), via the compiled law."""
    q0 = kinematics.initial_pose(db)  # x_t = theta_c in the initial pose (x_ofs makes it so)
    q = np.broadcast_to(q0.reshape((len(db),) + (1,) * (x_t.ndim - 1) + (5,)), x_t.shape + (5,)).copy()
    q[..., 4] = x_t
    return slider(db, q)


def free_slider(db: PairedBatch, T_m: np.ndarray, iters: int = 80):
    """Tendon-end displacement and slider state of an unloaded crawler, ``T_s(x_t) = T_m``.

    Parameters
    ----------
    db : PairedBatch
    T_m : numpy.ndarray, shape (N,) + S'
        Motor-side tension, N.

    Returns
    -------
    (x_t, SliderState)
        ``x_t`` in m; the state's ``T_s`` equals ``T_m`` to within 1e-9 N.
    """
    T_m = np.asarray(T_m, dtype=float)
    nd = T_m.ndim
    K, k_s, T_pt, x_max = (db.column(n, nd) for n in ("K", "k_s", "T_pt", "x_max"))
    lo = np.zeros(T_m.shape)
    hi = np.broadcast_to(x_max + (T_m + T_pt) / k_s + 2 * T_m / K + 1e-6, T_m.shape).copy()
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        below = _slider_at(db, mid).T_s < T_m
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    x_t = np.where(T_m > 0, 0.5 * (lo + hi), 0.0)
    st = _slider_at(db, x_t)
    return x_t, st


@dataclass
class FreeClosingResult:
    """Free closing of the hand over a tension ramp.

    Arrays have shape ``(M,)`` for one design or ``(N, M)`` for a batch
    (``M`` tensions), plus a trailing axis where noted; SI units.

    Attributes
    ----------
    T_m : numpy.ndarray
        Motor-side tension, N.
    q : numpy.ndarray, (..., 5)
        State (theta_M1, theta_I1, theta_M2, theta_I2 in rad; theta_c in m).
    T_s : numpy.ndarray
        Slider-side tension (= T_m, free belt), N.
    x_s, x_t : numpy.ndarray
        Slider position and tendon-end displacement, m.
    mode : numpy.ndarray of str
        Slider mode "a", "b" or "c".
    lambda_mp : numpy.ndarray, (..., 2)
        MP hard-stop reactions of fingers 1 and 2, N m.
    lambda_stopper : numpy.ndarray, (..., 2)
        Parallel-link stopper reactions, N m.
    lambda_mp_max, lambda_ip_max : numpy.ndarray, (..., 2)
        Reactions of the MP range stops (``theta_M <= theta_M_max``) and of the IP
        range stops (``theta_I <= theta_I_max``) of fingers 1 and 2, N m (0 off the stop).
    finger_contact_force : numpy.ndarray
        Horizontal force between the two DPs where they meet, N.
    midline_force : numpy.ndarray, (..., 2)
        Reaction of the centre-line constraints of a blocked-crawler closing (see
        :func:`~tendon_model.statics.solvers.constraints`), N; zero otherwise.
    phase : numpy.ndarray of str
        "stops" (both stops hold), "parallel" (MP flexing, DP held vertical),
        "ip_flexion" (stopper released), "fingers_met" (DPs touch),
        "mp_limit" (an MP rests on its range stop ``theta_M_max``, the DPs apart;
        its DP may still be on the stopper or, above the release, tilt inwards),
        "ip_limit" (an IP rests on its range stop ``theta_I_max``, the DPs apart).
        The first that applies in the order fingers_met, ip_limit, mp_limit, then
        the others.
    aperture : numpy.ndarray
        Gap between the DP inner faces, m (kinematics.aperture).
    fingertip_height : numpy.ndarray, (..., 2)
        Lowest point of each DP with the palm held where the tips start
        ``TIP_CLEARANCE`` above the ground, m (negative: the palm must lift).
    palm_lift : numpy.ndarray
        Palm rise that keeps the lower tip at ``TIP_CLEARANCE``, m (negative: the palm may descend).
    residual : numpy.ndarray
        Max-norm KKT residual of each equilibrium (N m, rad, m).
    converged : numpy.ndarray of bool
    in_range : numpy.ndarray of bool
        The posture is inside the range the planar model describes: every joint
        inside the mechanism's range (``0 <= theta_M <= theta_M_max``,
        ``theta_I <= theta_I_max``, see :func:`tendon_model.kinematics.in_joint_range`),
        each DP tilted inwards by at most 90 degrees (``0 <= phi <= pi/2``) and each PP
        short of pointing horizontally inwards (``theta_M < theta_ofs + pi/2``),
        and each DP's distal end on its own side of the centre line. Outside
        it the fingers would fold through each other or themselves (the
        model has no link-link collisions besides the DP-DP constraint).
    """

    T_m: np.ndarray
    q: np.ndarray
    T_s: np.ndarray
    x_s: np.ndarray
    x_t: np.ndarray
    mode: np.ndarray
    lambda_mp: np.ndarray
    lambda_stopper: np.ndarray
    lambda_mp_max: np.ndarray
    lambda_ip_max: np.ndarray
    finger_contact_force: np.ndarray
    midline_force: np.ndarray
    phase: np.ndarray
    aperture: np.ndarray
    fingertip_height: np.ndarray
    palm_lift: np.ndarray
    residual: np.ndarray
    converged: np.ndarray
    in_range: np.ndarray

    def to_dict(self) -> dict[str, np.ndarray]:
        """Fields as a dict of arrays."""
        return asdict(self)


def posture_in_range(db: PairedBatch, q: np.ndarray) -> np.ndarray:
    """See :attr:`FreeClosingResult.in_range`; ``q`` of shape ``(N,) + S' + (5,)``."""
    nd = q.ndim - 1
    th = db.column("theta_ofs", nd)
    ok = kinematics.in_joint_range(db, q, tol=1e-9)
    for m, i in ((0, 1), (2, 3)):
        phi = q[..., m] + q[..., i] - th
        ok &= (phi >= -1e-9) & (phi <= np.pi / 2) & (q[..., m] < th + np.pi / 2)
    s_end = db.column("l_D", nd) - db.column("tip_radius", nd)
    tol = 1e-9
    ok &= kinematics.dp_inner_point(db, q, 1, s_end)[..., 0] >= -tol
    ok &= kinematics.dp_inner_point(db, q, 2, s_end)[..., 0] <= tol
    return ok


def _released_path(db1: PairedBatch, theta_start: float, n: int = 97):
    """Free-closing path of one design after its stopper released, sampled, as a warm start.

    The DP's tilt past parallel ``phi`` runs up to ``phi_cap(theta_M) = theta_I_max -
    theta_ofs + theta_M``, where the IP reaches its range stop. Segment A (only if the
    stopper releases with the MP still on its stop): ``theta_M = 0`` and the DP tilts; the IP
    balance gives ``T = -S_I/a_I``, until the MP stop's reaction ``-(T*a_M + S_M)`` reaches
    0. Segment B: for each ``theta_M`` up to ``theta_M_max`` the tilt solves the IP balance
    with ``T`` from the MP balance (bisection); where the IP is driven past ``phi_cap`` it
    rests on its range stop and the MP balance alone gives ``T = -S_M/a_M``. Segment C (the
    MP on its range stop): ``theta_M = theta_M_max``, ``T = -S_I/a_I`` as in A, while the
    range stop's reaction ``T*a_M + S_M`` stays >= 0, up to ``phi_cap``; beyond, both joints
    rest on their range stops. The finger-finger contact is left out; ``met`` marks the
    samples where the DPs' distal face ends would have crossed. Returns ``(T_path, theta_M,
    phi, met)`` as 1-D arrays.
    """
    th_ofs = float(db1.theta_ofs[0])
    m_max = float(db1.theta_M_max[0])
    i_max = float(db1.theta_I_max[0])

    def coeffs(tM, ph):
        q = np.stack(np.broadcast_arrays(tM, th_ofs - tM + ph, tM, th_ofs - tM + ph, 0.0 * tM), -1)[None]
        a = act(db1, q, 1.0, free_tension(db1, q, 1.0))[0]
        sp_ = springs(db1, q)[0]
        return a[..., 0], a[..., 1], sp_[..., 0], sp_[..., 1]

    def cap(tM):
        return i_max - th_ofs + tM

    pieces_T, pieces_M, pieces_P = [], [], []
    if theta_start <= 0.0:
        ph = np.linspace(0.0, cap(0.0), n)
        a_M, a_I, S_M, S_I = coeffs(np.zeros(n), ph)
        with np.errstate(divide="ignore", invalid="ignore"):
            T = np.where(a_I > 0, -S_I / a_I, np.inf)
        lam_M = -(T * a_M + S_M)
        keep = np.cumprod(lam_M >= 0).astype(bool)
        pieces_T.append(T[keep])
        pieces_M.append(np.zeros(keep.sum()))
        pieces_P.append(ph[keep])
    tM_hi = min(th_ofs + np.pi / 2 - 1e-3, m_max)
    ph_c = 0.0  # tilt at which segment C starts
    if theta_start < tM_hi:
        tM = np.linspace(max(theta_start, 0.0), tM_hi, n)
        lo, hi = np.zeros(n), cap(tM)

        def h(ph):
            a_M, a_I, S_M, S_I = coeffs(tM, ph)
            with np.errstate(divide="ignore", invalid="ignore"):
                T = -(S_M - S_I) / (a_M - a_I)
            return T * a_I + S_I, T

        h_lo, h_hi = h(lo)[0], h(hi)[0]
        # No root below the cap with the IP driven to flex (h > 0): the IP rests on its range
        # stop; no root with h < 0 everywhere: the DP is back on its stopper.
        on_cap = (h_lo > 0) & (h_hi > 0)
        on_stop = (h_lo <= 0) & (h_hi <= 0)
        for _ in range(48):
            mid = 0.5 * (lo + hi)
            hm = h(mid)[0]
            up = np.sign(hm) == np.sign(h_lo)
            lo, hi, h_lo = np.where(up, mid, lo), np.where(up, hi, mid), np.where(up, hm, h_lo)
        ph = np.where(on_cap, cap(tM), np.where(on_stop, 0.0, 0.5 * (lo + hi)))
        _, T = h(ph)
        a_M, _, S_M, _ = coeffs(tM, ph)
        with np.errstate(divide="ignore", invalid="ignore"):
            T = np.where(on_cap, np.where(a_M > 0, -S_M / a_M, np.inf), T)
        pieces_T.append(np.where(np.isfinite(T) & (T >= 0), T, np.inf))
        pieces_M.append(tM)
        pieces_P.append(ph)
        ph_c = float(ph[-1])
    if tM_hi >= m_max:
        ph = np.linspace(ph_c, max(ph_c, cap(m_max)), n)
        a_M, a_I, S_M, S_I = coeffs(np.full(n, m_max), ph)
        with np.errstate(divide="ignore", invalid="ignore"):
            T = np.where(a_I > 0, -S_I / a_I, np.inf)
        keep = np.cumprod(T * a_M + S_M >= 0).astype(bool)
        pieces_T.append(np.where(np.isfinite(T[keep]) & (T[keep] >= 0), T[keep], np.inf))
        pieces_M.append(np.full(keep.sum(), m_max))
        pieces_P.append(ph[keep])
    T, tM, ph = (np.concatenate(x) for x in (pieces_T, pieces_M, pieces_P))
    z = np.stack([tM, th_ofs - tM + ph, tM, th_ofs - tM + ph], -1)[None]
    met = constraints(db1, z)[0][0, :, 4] < 0
    return np.maximum.accumulate(np.where(np.isfinite(T), T, np.inf)), tM, ph, met


def _initial_guess(db: PairedBatch, path: ParallelPath, T: np.ndarray):
    """Joint guess and active set, shapes ``(N, M, 4)`` and ``(N, M, 9)`` (:data:`~.solvers.CONSTRAINTS`).

    Before the stopper releases: the parallel path. After: :func:`_released_path`, where a
    tension at which that path has the DPs crossed starts from the posture in which they
    first met, with the finger contact active. The guess is clipped to the joint ranges and
    the range stops it touches start active.
    """
    N, M = T.shape
    th = np.empty((N, M))
    for i in range(N):
        th[i] = np.interp(T[i], path.tension_path[i], path.theta_M[i], left=0.0, right=path.theta_M[i, -1])
        # np.interp needs increasing x; the running max is non-decreasing, which it accepts.
    th = np.where(T <= path.closing_onset_tension[:, None], 0.0, th)
    released = T > path.ip_flexion_onset_tension[:, None]
    th = np.where(released, np.minimum(th, path.ip_flexion_onset_theta_M[:, None]), th)
    phi = np.zeros((N, M))
    met_rel = np.zeros((N, M), dtype=bool)
    stop = T <= path.closing_onset_tension[:, None]
    for i in np.flatnonzero(released.any(axis=1)):
        Tp, tM, ph, met = _released_path(db.take(np.array([i])), float(path.ip_flexion_onset_theta_M[i]))
        r = released[i]
        if Tp.size == 0:
            continue
        fin = np.isfinite(Tp)
        Tp, tM, ph, met = Tp[fin], tM[fin], ph[fin], met[fin]
        if Tp.size == 0:
            continue
        th[i, r] = np.interp(T[i, r], Tp, tM)
        phi[i, r] = np.interp(T[i, r], Tp, ph)
        # Where the sampled path has the DPs crossed, start from the first sample of that run.
        k = np.clip(np.searchsorted(Tp, T[i, r], side="right") - 1, 0, Tp.size - 1)
        first = np.maximum.accumulate(np.where(met, -1, np.arange(Tp.size))) + 1
        k0 = np.minimum(first[k], Tp.size - 1)
        hit = met[k]
        th[i, r] = np.where(hit, tM[k0], th[i, r])
        phi[i, r] = np.where(hit, ph[k0], phi[i, r])
        stop[i, r] = th[i, r] <= 0.0
        met_rel[i, r] = hit
    theta_ofs = db.column("theta_ofs", 2)
    m_max, i_max = db.column("theta_M_max", 2), db.column("theta_I_max", 2)
    th = np.clip(th, 0.0, m_max)
    th_I = np.minimum(theta_ofs - th + np.maximum(phi, 0.0), i_max)
    z = np.stack([th, th_I, th, th_I], axis=-1)
    active = np.zeros((N, M, len(CONSTRAINTS)), dtype=bool)
    active[..., 0] = active[..., 2] = stop
    # After the release the sampled path may bring the DP back onto its stopper (phi = 0).
    active[..., 1] = active[..., 3] = ~released | (phi <= 0.0)
    ended = (T >= path.closing_end_tension[:, None]) & ~released
    active[..., 4] = (ended & (path.end_state[:, None] == "fingers_met")) | met_rel
    active[..., 5] = active[..., 7] = th >= m_max - 1e-12
    active[..., 6] = active[..., 8] = released & (th_I >= i_max - 1e-12)
    return z, active


def free_closing(
    design: GripperDesign | DesignBatch,
    T_m: np.ndarray | float,
    solver: str = "newton",
    raise_on_failure: bool = False,
    *,
    direction: str | None = None,
    mu_t: float | np.ndarray | None = None,
    F_sl: float | np.ndarray | None = None,
    tau_f: float | np.ndarray | None = None,
) -> FreeClosingResult:
    """Equilibria of the hand closing in the air (free crawler) at the given tensions.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s).
    T_m : float or array_like, shape (M,)
        Motor-side tensions, N (>= 0).
    solver : {"newton", "scipy", "casadi"}
        Backend for the constrained equilibrium (see :mod:`~tendon_model.statics.solvers`).
    raise_on_failure : bool
        Raise :class:`~tendon_model.errors.CrawlergripError` if any equilibrium
        does not converge (default: flag it in ``converged``).
    direction : {"closing", "releasing"}, optional
        Loading path for the friction terms: tension rising (default) or falling.
    mu_t, F_sl, tau_f : float or array_like, optional
        Friction constants replacing the design's: capstan coefficient (1),
        slider friction (N), joint friction (N m); see ``docs/model.md``.

    Returns
    -------
    FreeClosingResult
        Shapes ``(M,)`` for a GripperDesign, ``(N, M)`` for a batch.
    """
    check_solver(solver)
    db, single = as_paired(design, direction, mu_t, F_sl, tau_f)
    T = np.atleast_1d(np.asarray(T_m, dtype=float))
    if T.ndim != 1:
        raise CrawlergripError(f"T_m must be a scalar or a 1-D array of tensions, got shape {T.shape}")
    if np.any(~np.isfinite(T)) or np.any(T < 0):
        raise CrawlergripError("T_m must be finite and >= 0 N")
    N, M = len(db), len(T)
    TT = np.broadcast_to(T, (N, M))
    path = parallel_path(db)
    z0, a0 = _initial_guess(db, path, TT)
    pb = HandProblem(db, TT, "free", 0.0)
    eq = solve_equilibrium(pb, z0, a0, solver=solver)
    if not eq.converged.all():
        eq = continuation(pb, eq, solver)
    out = _assemble(db, pb, eq, path)
    if raise_on_failure and not out.converged.all():
        bad = np.argwhere(~out.converged)[0]
        raise CrawlergripError(
            f"free_closing did not converge for design {bad[0]} at T_m={T[bad[1]]:g} N "
            f"(residual {out.residual[tuple(bad)]:.2e})"
        )
    if single:
        out = FreeClosingResult(**{k: v[0] for k, v in asdict(out).items()})
    return out


def _assemble(db: PairedBatch, pb: HandProblem, eq, path: ParallelPath | None) -> FreeClosingResult:
    z = eq.z
    N, M = z.shape[:2]
    TT = np.broadcast_to(pb.T_m, (N, M)).astype(float)
    if pb.crawler == "free":
        # The belt sits where the slider law returns T_s = T_m (compiled law, inverted);
        # with capstan friction T_s = T_m*a_m/a_s, the unloaded belt's balance at the posture.
        q0 = np.concatenate([z, np.zeros((N, M, 1))], axis=-1)
        x_t, st = free_slider(db, free_tension(db, q0, TT))
        theta_c = x_t - slider(db, q0).x_t
        q = np.concatenate([z, theta_c[..., None]], axis=-1)
    else:
        tc = np.broadcast_to(np.asarray(pb.theta_c, dtype=float), (N, M))
        q = np.concatenate([z, tc[..., None]], axis=-1)
        st = slider(db, q)
        x_t = st.x_t
    x_s, T_s, mode = st.x_s, st.T_s, st.mode
    lam = eq.lam
    act_ = eq.active
    cs, rs = pb.contact_slice, pb.range_slice
    act_r, lam_r = act_[..., rs], lam[..., rs]
    phase = np.where(
        act_[..., cs].any(-1),
        "fingers_met",
        np.where(
            act_r[..., [1, 3]].any(-1),
            "ip_limit",
            np.where(
                act_r[..., [0, 2]].any(-1),
                "mp_limit",
                np.where(
                    act_[..., 0] & act_[..., 2],
                    "stops",
                    np.where(act_[..., 1] & act_[..., 3], "parallel", "ip_flexion"),
                ),
            ),
        ),
    )
    ap = kinematics.aperture(db, q)
    y0 = kinematics.palm_height_for_tip_clearance(db, kinematics.initial_pose(db)[:, None, :], TIP_CLEARANCE)
    tips = kinematics.fingertip_height(db, q, y0)
    lift = TIP_CLEARANCE - tips.min(-1)
    return FreeClosingResult(
        T_m=TT,
        q=q,
        T_s=np.asarray(T_s, float),
        x_s=np.asarray(x_s, float),
        x_t=np.asarray(x_t, float),
        mode=mode,
        lambda_mp=lam[..., [0, 2]],
        lambda_stopper=lam[..., [1, 3]],
        lambda_mp_max=lam_r[..., [0, 2]],
        lambda_ip_max=lam_r[..., [1, 3]],
        finger_contact_force=np.zeros(lam.shape[:-1]) if pb.midline else lam[..., cs][..., 0],
        midline_force=lam[..., cs] if pb.midline else np.zeros(lam.shape[:-1] + (2,)),
        phase=phase,
        aperture=ap,
        fingertip_height=tips,
        palm_lift=lift,
        residual=eq.residual,
        converged=eq.converged,
        in_range=posture_in_range(db, q),
    )
