"""The parallel path of free closing: the MP flexes while the stopper holds the DP vertical.

With ``theta_I = theta_ofs - theta_M`` (both DPs on the parallel-link
stopper, :func:`parallel_posture`) the two joint balances of a finger reduce
to the 1-D equation ``tau~_M - tau~_I + (spring_M - spring_I) = 0`` (the
stopper's multiplier ``lambda_s = -(tau~_I + spring_I)`` is eliminated),
which is linear in the tension, so the path is parametrized by ``theta_M``:
``T(theta_M) = -(spring_M - spring_I) / (a_M - a_I)`` with ``a`` the moment
arms per newton (free crawler). Where ``T(theta_M)`` is not monotonic the
hand snaps through; the path follows its running maximum. It ends where the
stopper releases (``lambda_s`` reaches 0), the DPs meet, or the MP reaches
``theta_M_max`` (:data:`PATH_END_STATES`). The whole free closing, with the
phases before and after, is :mod:`tendon_model.statics.closing`. SI units.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..design import DesignBatch, GripperDesign
from ..errors import CrawlergripError
from ._model import PairedBatch, act, act_terms, as_paired, free_tension, has_capstan, spring_terms, springs

__all__ = [
    "ParallelPath",
    "parallel_path",
    "parallel_posture",
    "theta_meet",
    "theta_parallel_end",
    "PATH_END_STATES",
]

#: How the parallel (stopper-held) path of :func:`parallel_path` ends.
PATH_END_STATES: tuple[str, ...] = ("fingers_met", "mp_limit", "ip_flexion")


def parallel_posture(
    db: PairedBatch,
    theta_M1: np.ndarray,
    theta_M2: np.ndarray | None = None,
    theta_c: np.ndarray | float = 0.0,
) -> np.ndarray:
    """Full states with both DPs on the stopper (``theta_I = theta_ofs - theta_M``), shape ``S + (5,)``.

    ``theta_M*`` have shape ``(N,) + S'`` (rad); ``theta_M2`` defaults to ``theta_M1``.
    The angles are used as given: whether they lie in the joint ranges is
    :func:`posture_in_range` (or :func:`tendon_model.kinematics.in_joint_range`).
    """
    theta_M1 = np.asarray(theta_M1, dtype=float)
    theta_M2 = theta_M1 if theta_M2 is None else np.asarray(theta_M2, dtype=float)
    theta_M1, theta_M2 = np.broadcast_arrays(theta_M1, theta_M2)
    th = db.column("theta_ofs", theta_M1.ndim)
    tc = np.broadcast_to(np.asarray(theta_c, dtype=float), theta_M1.shape)
    return np.stack(np.broadcast_arrays(theta_M1, th - theta_M1, theta_M2, th - theta_M2, tc), axis=-1)


def _path_coefficients(db: PairedBatch, theta_M: np.ndarray):
    """Per-newton moment arms and spring torques of finger 1 on the parallel path.

    Returns ``(a_M, a_I, S_M, S_I)``, each shaped like ``theta_M``: ``a`` in N m/N
    (free crawler, ``T_s = T_m``), ``S`` in N m.
    """
    if has_capstan(db):
        q = parallel_posture(db, theta_M)
        a = act(db, q, 1.0, free_tension(db, q, 1.0))
        s = springs(db, q)
        return a[..., 0], a[..., 1], s[..., 0], s[..., 1]
    # Without capstan friction T_s = T_m = 1 N: evaluate the compiled terms on the
    # components directly (the same numbers as above, without stacking states and outputs).
    theta_M = np.asarray(theta_M, dtype=float)
    nd = theta_M.ndim
    theta_I = db.column("theta_ofs", nd) - theta_M
    # Finger 2 mirrors finger 1; only finger 1's outputs are used.
    if db.flag("finger1"):
        cols = (theta_M, theta_I, 0.0, 0.0, 0.0)
    else:
        cols = (theta_M, theta_I, theta_M, theta_I, 0.0)
    a = act_terms(db, cols, 1.0, 1.0, nd)
    s = spring_terms(db, cols, nd)
    shape = theta_I.shape  # theta_M broadcast against the design axis
    return tuple(
        v
        if isinstance(v, np.ndarray) and v.shape == shape and v.dtype == float
        else np.broadcast_to(np.asarray(v, dtype=float), shape)
        for v in (a[0], a[1], s[0], s[1])
    )


@dataclass
class ParallelPath:
    """The free-closing path with the stopper holding, sampled in ``theta_M``.

    All arrays have shape ``(N, n)`` (grid) or ``(N,)`` (per design); SI units.

    Attributes
    ----------
    theta_M : numpy.ndarray
        Grid of MP angles from 0 to ``theta_end``, rad.
    tension : numpy.ndarray
        Tension that holds the hand at each grid angle, ``T(theta_M)``, N (inf
        where the tendon cannot flex the MP against the springs).
    tension_path : numpy.ndarray
        Running maximum of ``tension``: the tension at which quasi-static
        closing reaches each angle, N.
    lambda_s : numpy.ndarray
        Stopper multiplier at each grid angle under ``tension``, N m.
    theta_meet : numpy.ndarray
        MP angle at which the DP inner faces meet (aperture 0), rad; it may lie
        beyond ``theta_M_max``.
    theta_end : numpy.ndarray
        Where the parallel path ends, ``min(theta_meet, theta_M_max)``, rad.
    end_state : numpy.ndarray of str
        How it ends (:data:`PATH_END_STATES`): ``"fingers_met"`` (the DPs meet,
        parallel), ``"mp_limit"`` (the MP reaches its range stop ``theta_M_max``
        first), ``"ip_flexion"`` (the stopper releases first).
    closing_onset_tension : numpy.ndarray
        ``T(0)``: the MP leaves its hard stop above it, N.
    ip_flexion_onset_tension : numpy.ndarray
        Tension at which the stopper releases, N: where ``lambda_s`` first reaches
        0 on the path, or, for ``"mp_limit"``, where it reaches 0 with the MP held on
        its range stop as the tension rises further; inf if the DPs meet first
        (or, on the MP range stop, if it never releases).
    ip_flexion_onset_theta_M : numpy.ndarray
        MP angle there, rad (``theta_end`` if the path ends first).
    closing_end_tension : numpy.ndarray
        Tension at which the parallel path ends (the DPs meet, or the MP reaches
        ``theta_M_max``), N (inf if the stopper releases first).
    residual : numpy.ndarray
        Largest torque residual of the refined onset points, N m.
    """

    theta_M: np.ndarray
    tension: np.ndarray
    tension_path: np.ndarray
    lambda_s: np.ndarray
    theta_meet: np.ndarray
    theta_end: np.ndarray
    end_state: np.ndarray
    closing_onset_tension: np.ndarray
    ip_flexion_onset_tension: np.ndarray
    ip_flexion_onset_theta_M: np.ndarray
    closing_end_tension: np.ndarray
    residual: np.ndarray

    def to_dict(self) -> dict[str, np.ndarray]:
        """Fields as a dict of arrays."""
        return asdict(self)


def theta_meet(db: PairedBatch) -> np.ndarray:
    """MP angle at which the DP inner faces meet in the parallel posture, rad, shape (N,).

    Solves ``l_M + 2*l_P*cos(alpha_P) - t = 0`` on the closing branch (``alpha_P < 0``).
    """
    c = (db.link_thickness - db.l_M) / (2 * db.l_P)
    if np.any(c < -1):
        bad = int(np.argmax(c < -1))
        raise CrawlergripError(f"design {bad}: l_M - link_thickness > 2*l_P, the DPs can never meet")
    c = np.minimum(c, 1.0)
    return db.theta_ofs - np.pi / 2 + np.arccos(c)


def theta_parallel_end(db: PairedBatch) -> np.ndarray:
    """MP angle where the parallel path ends, ``min(theta_meet, theta_M_max)``, rad, shape (N,)."""
    return np.minimum(theta_meet(db), db.theta_M_max)


def _tension_of(db: PairedBatch, theta_M: np.ndarray):
    return _tension_from(*_path_coefficients(db, theta_M))


def _tension_from(a_M, a_I, S_M, S_I):
    """``(T, lambda_s, a_I, S_I)`` on the parallel path from :func:`_path_coefficients`' output."""
    den = a_M - a_I
    # T = max(where(den > 0, -(S_M - S_I)/den, inf), 0) and lam = -(T*a_I + S_I), in place.
    num = np.subtract(S_M, S_I)
    np.negative(num, out=num)
    with np.errstate(divide="ignore", invalid="ignore"):
        np.divide(num, den, out=num)
    T = np.where(den > 0, num, np.inf)
    np.maximum(T, 0.0, out=T)
    lam = np.multiply(T, a_I)
    np.add(lam, S_I, out=lam)
    np.negative(lam, out=lam)
    return T, lam, a_I, S_I


def parallel_path(design: GripperDesign | DesignBatch | PairedBatch, n: int = 257) -> ParallelPath:
    """Sample the parallel (stopper-held) free-closing path of every design.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s).
    n : int
        Grid points in ``theta_M`` between 0 and ``theta_end = min(theta_meet,
        theta_M_max)``; onset points are refined on the grid interval by regula falsi.

    Returns
    -------
    ParallelPath
        Arrays with a leading design axis of length N (1 for a single design).
    """
    db, _ = as_paired(design)
    tm = theta_meet(db)
    te = theta_parallel_end(db)
    at_limit = db.theta_M_max < tm
    grid = te[:, None] * np.linspace(0.0, 1.0, n)[None, :]
    T, lam, a_I, S_I = _tension_of(db, grid)
    T_path = np.maximum.accumulate(T, axis=1)
    # On the path, the hand sits at grid angles where T equals its running max;
    # the stopper releases at the first such angle with lambda_s < 0.
    on_path = T >= T_path - 1e-12 * np.maximum(T_path, 1.0)
    release = on_path & (lam < 0)
    has_rel = release.any(axis=1)
    k = np.where(has_rel, np.argmax(release, axis=1), n - 1)
    # Refine the release angle between grid k-1 and k (lambda_s crosses 0 along the path).
    lo = grid[np.arange(len(k)), np.maximum(k - 1, 0)]
    hi = grid[np.arange(len(k)), k]
    rows = np.arange(len(k))
    km = np.maximum(k - 1, 0)
    th_rel, T_rel, res = _refine_release(
        db, lo, hi, has_rel & (k > 0), T[rows, k], lam[rows, km], lam[rows, k]
    )
    # Released already at theta_M = 0 (k == 0): onset at T where lambda_s(0, T) = 0.
    a_M0, a_I0, S_M0, S_I0 = coef0 = _path_coefficients(db, np.zeros_like(tm))
    T0, lam0, _, _ = _tension_from(*coef0)
    with np.errstate(divide="ignore", invalid="ignore"):
        T_rel0 = np.where(a_I0 > 0, -S_I0 / a_I0, np.inf)
    at0 = has_rel & (k == 0)
    end_T = np.where(has_rel, np.inf, T_path[:, -1])
    # On the MP range stop the MP is held while the tension rises further; the stopper
    # releases there when lambda_s = -(T*a_I + S_I) reaches 0 (never if a_I <= 0).
    a_Ie, S_Ie = a_I[:, -1], S_I[:, -1]  # the grid ends at theta_end
    with np.errstate(divide="ignore", invalid="ignore"):
        T_lim = np.where(a_Ie > 0, -S_Ie / a_Ie, np.inf)
    lim_rel = ~has_rel & at_limit & np.isfinite(end_T) & np.isfinite(T_lim)
    T_lim = np.maximum(T_lim, end_T)
    ip_T = np.where(has_rel, np.where(at0, np.minimum(T_rel0, T0), T_rel), np.where(lim_rel, T_lim, np.inf))
    ip_th = np.where(has_rel, np.where(at0, 0.0, th_rel), te)
    end_state = np.where(has_rel, "ip_flexion", np.where(at_limit, "mp_limit", "fingers_met"))
    return ParallelPath(grid, T, T_path, lam, tm, te, end_state, T0, ip_T, ip_th, end_T, res)


def _refine_release(
    db: PairedBatch,
    lo: np.ndarray,
    hi: np.ndarray,
    mask: np.ndarray,
    T_hi: np.ndarray,
    lam_lo: np.ndarray,
    lam_hi: np.ndarray,
    iters: int = 30,
):
    """Angle in [lo, hi] where lambda_s(theta, T(theta)) = 0, its tension and torque residual.

    Illinois regula falsi on the designs in ``mask`` only (the others get ``hi``).
    ``T_hi`` is the path tension at ``hi`` (N) and ``lam_lo``, ``lam_hi`` the stopper
    multipliers at ``lo`` and ``hi`` (N m), as :func:`_tension_of` gives them.
    """
    th = hi.copy()
    T_out = np.array(T_hi, dtype=float)
    res = np.zeros(len(hi))
    idx = np.flatnonzero(mask)
    if idx.size:
        sub = db.take(idx)
        a, b = lo[idx].copy(), hi[idx].copy()
        fa, fb = lam_lo[idx], lam_hi[idx]
        side = np.zeros(idx.size)
        for _ in range(iters):
            with np.errstate(divide="ignore", invalid="ignore"):
                c = np.where(fb != fa, b - fb * (b - a) / (fb - fa), 0.5 * (a + b))
            c = np.where(np.isfinite(c) & (c > np.minimum(a, b)) & (c < np.maximum(a, b)), c, 0.5 * (a + b))
            fc = _tension_of(sub, c)[1]
            same = np.sign(fc) == np.sign(fb)
            # Illinois: halve the retained end's value when the same end is kept twice.
            fa = np.where(same, np.where(side == 1, fa / 2, fa), fb)
            a = np.where(same, a, b)
            side = np.where(same, 1, -1)
            b, fb = c, fc
            if np.all(np.abs(fc) < 1e-13):
                break
        a_M, a_I, S_M, S_I = coef = _path_coefficients(sub, b)
        T, lam, _, _ = _tension_from(*coef)
        th[idx], T_out[idx] = b, T
        res[idx] = np.maximum(np.abs(T * (a_M - a_I) + S_M - S_I), np.abs(lam))
    return th, T_out, res
