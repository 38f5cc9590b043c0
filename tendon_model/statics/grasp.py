"""Parallel grasp: both DPs on their stoppers, pressing an object of width ``w`` between their inner faces.

Posture. With the DP held vertical (``theta_I = theta_ofs - theta_M``) the
inner face of finger ``k`` lies at the distance
``D = l_M/2 + l_P*cos(alpha_P) - t/2`` from the hand's centre line. A width
below the rest aperture is reached only on the *closing branch*
``alpha_P < 0`` (the PP pointing below horizontal, ``theta_M > 2*theta_ofs - pi``),
the one this module uses: ``alpha_P = -arccos((D - l_M/2 + t/2)/l_P)``.
The MP must stay in its range, ``theta_M <= theta_M_max``
(:func:`tendon_model.kinematics.in_joint_range`): the narrowest face
distance in parallel is ``D`` at ``theta_M_max``, and a width that needs a
larger ``theta_M`` is out of range (infeasible), not extrapolated.

Force. The object pushes each DP face outwards with a horizontal normal force
``f`` at a distance ``s`` from the IP along the DP. With ``b = J^T n`` (``J``
the contact Jacobian of :func:`tendon_model.kinematics.contact_jacobian`,
``n`` the face's inward normal) the joint balances read::

    MP:  Q_M + lambda_s - f*b_M = 0        IP:  Q_I + lambda_s - f*b_I = 0

with ``Q`` tendon (eq. 1) plus spring torques and ``lambda_s >= 0`` the
stopper reaction. Subtracting eliminates ``lambda_s``::

    f = (Q_M - Q_I) / (b_M - b_I),         lambda_s = f*b_I - Q_I

For a vertical DP ``b_M - b_I = y_MP - y_IP`` does not depend on ``s``: a
DP that only translates transmits the same horizontal force wherever it is
touched. ``b_I = s``, so the stopper holds (``lambda_s >= 0``) iff the
contact is low enough, ``s >= s_min = Q_I / f``.

Crawler. Finger 1's torques need only ``T_m``; finger 2's depend on
``T_s``: ``crawler="free"`` gives ``T_s = T_m`` (identical fingers),
``"blocked"`` holds the belt at ``theta_c`` and takes ``T_s`` from the slider
law at the posture (default ``theta_c``: where free closing brought the belt
when the faces reached the width, i.e. the belt is gripped by the object from
first contact on).

Balanced pair. An object free to slide sideways moves until the two forces
are equal. :func:`parallel_grasp` solves ``f1(d) = f2(d)`` for the lateral
offset ``d`` of the object (faces at ``+w/2 + d`` and ``-(w/2 - d)``) by
bisection, searching from the centred posture towards the weaker finger: its
force grows without bound as its PP approaches horizontal (toggle). For
narrow objects the stronger finger may reach the end of its closing branch
first (its MP on the range stop ``theta_M_max``, or its PP pointing
horizontally inwards) before the forces equalize: then
no balanced pair exists in the model's range, ``balanced`` is False and
``force`` is NaN (the object would be pushed against the weaker finger until
something the model lacks stops it). With a free crawler the fingers are
identical and the pair is balanced at the centre.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .. import kinematics
from ..design import DesignBatch, GripperDesign
from ..errors import CrawlergripError
from ._model import (
    PairedBatch,
    act,
    act_terms,
    as_paired,
    free_tension,
    has_capstan,
    slider,
    spring_terms,
    springs,
)
from .parallel import parallel_posture
from .problem import check_crawler
from .solvers import check_solver

__all__ = [
    "ParallelGraspResult",
    "parallel_grasp",
    "theta_M_for_face",
    "finger_parallel_force",
    "face_distance",
    "face_distance_min",
]


def face_distance(db: PairedBatch, theta_M: np.ndarray) -> np.ndarray:
    """Distance of a vertical DP's inner face from the centre line, m (``theta_M`` shape ``(N,) + S'``)."""
    q = parallel_posture(db, theta_M)
    return kinematics.dp_inner_point(db, q, 1, 0.0)[..., 0]


def theta_M_for_face(db: PairedBatch, D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """MP angle (closing branch) that puts a vertical DP's inner face at distance ``D`` (m).

    Returns ``(theta_M, feasible)``; ``feasible`` is False where ``D`` is outside the
    closing branch (beyond the PP-horizontal toggle, or past the PP pointing inwards) or
    where the posture leaves the joint ranges (``theta_M`` outside ``[0, theta_M_max]``;
    the IP, at ``theta_ofs - theta_M``, stays below ``theta_I_max`` then). ``theta_M``
    itself is returned unclipped, so an out-of-range angle can be reported.
    """
    D = np.asarray(D, dtype=float)
    nd = D.ndim
    g = lambda n: db.column(n, nd)  # noqa: E731
    c = (D - g("l_M") / 2 + g("link_thickness") / 2) / g("l_P")
    feasible = (c > -1.0) & (c < 1.0)
    aP = -np.arccos(np.clip(c, -1.0, 1.0))
    th = g("theta_ofs") - np.pi / 2 - aP
    feasible = feasible & (th >= 0.0) & (th <= g("theta_M_max"))
    return th, feasible


def face_distance_min(db: PairedBatch, state_ndim: int = 0) -> np.ndarray:
    """Smallest distance of a vertical DP's inner face from the centre line inside the MP range, m.

    The face distance at ``theta_M_max`` (the closing branch only narrows with
    ``theta_M``), shaped ``(N,) + (1,) * state_ndim``; negative when the range
    lets the face cross the centre line.
    """
    g = lambda n: db.column(n, state_ndim + 1)  # noqa: E731
    aP = g("theta_ofs") - np.pi / 2 - g("theta_M_max")
    return g("l_M") / 2 + g("l_P") * np.cos(aP) - g("link_thickness") / 2


def finger_parallel_force(db: PairedBatch, q: np.ndarray, finger: int, T_m, T_s, s) -> dict[str, np.ndarray]:
    """Normal force and stopper reaction of one finger in the parallel posture.

    Parameters
    ----------
    db : PairedBatch
        Designs paired with the leading axis of ``q``.
    q : numpy.ndarray, shape (N,) + S' + (5,)
        States with the finger's DP on its stopper, rad and m.
    finger : {1, 2}
    T_m, T_s : array_like
        Tensions, N.
    s : array_like
        Contact distance from the IP along the DP, m.

    Returns
    -------
    dict
        ``force`` (N), ``lambda_s`` (N m), ``s_min`` (m, lowest contact for which the
        stopper holds), ``b`` (the lever ``J^T n``, m, shape (..., 2)).
    """
    tau = act(db, q, T_m, T_s)[..., :4] + springs(db, q)
    j = 0 if finger == 1 else 2
    return _finger_force(tau[..., j], tau[..., j + 1], _lever(db, q, finger, s))


def _lever(db: PairedBatch, q: np.ndarray, finger: int, s) -> np.ndarray:
    """``b = J^T n`` of a contact at ``s`` (m from the IP) on a vertical DP face, m, shape (..., 2)."""
    J = kinematics.contact_jacobian(db, q, finger, "D", s)
    # Inward normal of a vertical DP face: towards the hand centre.
    n = np.array([-1.0, 0.0]) if finger == 1 else np.array([1.0, 0.0])
    return np.einsum("...ij,i->...j", J, n)


def _finger_force(Q_M: np.ndarray, Q_I: np.ndarray, b: np.ndarray) -> dict[str, np.ndarray]:
    """:func:`finger_parallel_force` from the finger's MP and IP torques (N m) and its lever ``b``."""
    den = b[..., 0] - b[..., 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        f = (Q_M - Q_I) / den
        s_min = np.where(f > 0, Q_I / f, np.inf)
    lam = f * b[..., 1] - Q_I
    return {"force": f, "lambda_s": lam, "s_min": s_min, "b": b, "Q": np.stack([Q_M, Q_I], -1)}


@dataclass
class ParallelGraspResult:
    """Parallel grasp forces; arrays of shape ``S`` (one design) or ``(N,) + S`` (batch), SI.

    Attributes
    ----------
    width, T_m : numpy.ndarray
        Object width (m) and motor tension (N), broadcast.
    force_finger1, force_finger2 : numpy.ndarray
        Normal force each finger exerts with the object centred, N.
    force : numpy.ndarray
        The balanced pair: the common force once the object has slid sideways
        so that both fingers push equally, N (equal to the centred forces for a
        free crawler). With capstan friction and a free crawler: the mean of the
        two centred forces (``balanced`` then says whether they are equal).
    offset : numpy.ndarray
        Lateral shift of the object for the balanced pair (+x towards finger 1), m.
    theta_M1, theta_M2 : numpy.ndarray
        MP angles of the balanced pair, rad (closing branch); where the width is out of
        the MP range they are the angles it would need (beyond ``theta_M_max``).
    T_s : numpy.ndarray
        Slider-side tension at the balanced pair, N.
    s : numpy.ndarray
        Contact distance from the IP along the DP used for the stopper check, m.
    lambda_s1, lambda_s2 : numpy.ndarray
        Stopper reactions at the balanced pair, N m.
    s_min1, s_min2 : numpy.ndarray
        Lowest contact (distance from the IP) for which each stopper holds, m.
    stopper_holds : numpy.ndarray of bool
        Both reactions >= 0 at ``s``.
    feasible : numpy.ndarray of bool
        ``0 < width < aperture_rest``, the centred posture lies on the closing branch
        and inside the joint ranges (``theta_M <= theta_M_max``: the width is at least
        the parallel aperture there). Infeasible entries have forces 0.
    balanced : numpy.ndarray of bool
        A lateral offset equalizing the two forces was found (always True for a free
        crawler); where False, ``force`` is NaN on purpose (no equilibrium in range).
    branch : str
        ``"closing"`` (``alpha_P < 0``), the only branch used.
    crawler : str
        ``"free"`` or ``"blocked"``.
    residual : numpy.ndarray
        ``|f1 - f2|`` at the balanced pair, N.
    converged : numpy.ndarray of bool
        Every entry is either infeasible or balanced.
    """

    width: np.ndarray
    T_m: np.ndarray
    force_finger1: np.ndarray
    force_finger2: np.ndarray
    force: np.ndarray
    offset: np.ndarray
    theta_M1: np.ndarray
    theta_M2: np.ndarray
    T_s: np.ndarray
    s: np.ndarray
    lambda_s1: np.ndarray
    lambda_s2: np.ndarray
    s_min1: np.ndarray
    s_min2: np.ndarray
    stopper_holds: np.ndarray
    feasible: np.ndarray
    balanced: np.ndarray
    residual: np.ndarray
    converged: np.ndarray
    branch: str = "closing"
    crawler: str = "free"

    def to_dict(self) -> dict:
        """Fields as a dict (arrays and the two labels)."""
        return asdict(self)


def _contact_theta_c(db: PairedBatch, theta_M: np.ndarray) -> np.ndarray:
    """Belt position when free closing brings the faces to the posture ``theta_M``, m.

    The free-closing tension there is read off the parallel path (the tension
    that holds the posture; if the stopper has released before, the same
    expression is used as an approximation). ``T_s = T_m = T_c`` and the slider
    law give ``x_t``, hence ``theta_c``.
    """
    from .parallel import _tension_of

    T_c, _, _, _ = _tension_of(db, theta_M)
    T_c = np.where(np.isfinite(T_c), T_c, 0.0)
    nd = theta_M.ndim
    K, k_s, T_pt, x_max = (db.column(n, nd) for n in ("K", "k_s", "T_pt", "x_max"))
    x_s = np.clip((T_c - T_pt) / k_s, 0.0, x_max)
    x_t = x_s + T_c / K
    x_t0 = slider(db, parallel_posture(db, theta_M)).x_t
    return x_t - x_t0


def _parallel_forces(db: PairedBatch, q: np.ndarray, s, tensions) -> list[tuple[dict, dict]]:
    """:func:`finger_parallel_force` of both fingers at ``q`` for each ``(T_m, T_s)`` of ``tensions``.

    The springs and the levers do not depend on the tensions and are evaluated once;
    the numbers are those of separate :func:`finger_parallel_force` calls.
    """
    nd = q.ndim - 1
    shape = q.shape[:-1]
    cols = [q[..., i] for i in range(5)]
    sp = spring_terms(db, cols, nd)
    levers = (_lever(db, q, 1, s), _lever(db, q, 2, s))
    out = []
    for T_m, T_s in tensions:
        a = act_terms(db, cols, T_m, T_s, nd)
        tau = [np.broadcast_to(np.asarray(a[k] + sp[k], dtype=float), shape) for k in range(4)]
        out.append((_finger_force(tau[0], tau[1], levers[0]), _finger_force(tau[2], tau[3], levers[1])))
    return out


def _forces_at(db, width, T_m, d, s, crawler, theta_c):
    D1, D2 = width / 2 + d, width / 2 - d
    th1, ok1 = theta_M_for_face(db, D1)
    th2, ok2 = theta_M_for_face(db, D2)
    q = parallel_posture(db, th1, th2, theta_c)
    T_s = free_tension(db, q, T_m) if crawler == "free" else slider(db, q).T_s
    T_s = np.broadcast_to(np.asarray(T_s, dtype=float), th1.shape)
    ((r1, r2),) = _parallel_forces(db, q, s, [(T_m, T_s)])
    return r1, r2, th1, th2, T_s, ok1 & ok2


def parallel_grasp(
    design: GripperDesign | DesignBatch,
    width: np.ndarray | float,
    T_m: np.ndarray | float,
    crawler: str = "free",
    s: np.ndarray | float | None = None,
    theta_c: np.ndarray | float | None = None,
    solver: str = "newton",
    *,
    direction: str | None = None,
    mu_t: float | np.ndarray | None = None,
    F_sl: float | np.ndarray | None = None,
    tau_f: float | np.ndarray | None = None,
) -> ParallelGraspResult:
    """Normal forces of a parallel grasp (both DPs on the stopper) of width ``width`` at tension ``T_m``.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s).
    width : float or array_like
        Object width between the DP inner faces, m (> 0).
    T_m : float or array_like
        Motor-side tension, N (>= 0); broadcasts against ``width``.
    crawler : {"free", "blocked"}
        Belt condition (see the module docstring).
    s : float or array_like, optional
        Contact distance from the IP along the DP for the stopper check, m,
        in ``[0, l_D - tip_radius]``; default the DP's middle, ``l_D/2``.
    theta_c : float or array_like, optional
        Belt position for ``crawler="blocked"``, m; default: where free closing
        left the belt on reaching the width.
    solver : str
        Accepted for a uniform API; the balanced pair is a bracketed 1-D root
        (bisection) whatever the value.
    direction : {"closing", "releasing"}, optional
        Loading path of the friction terms: the tension rose to ``T_m``
        (default; friction opposes the pinch) or fell to it (friction holds it).
    mu_t, F_sl, tau_f : float or array_like, optional
        Friction constants replacing the design's (docs/model.md). With capstan
        friction a free belt no longer gives identical fingers (finger 2 sees the
        tension after the path's wraps), so the balanced pair is searched as for
        a blocked belt.

    Returns
    -------
    ParallelGraspResult
    """
    check_crawler(crawler)
    check_solver(solver)
    db, single = as_paired(design, direction, mu_t, F_sl, tau_f)
    w = np.asarray(width, dtype=float)
    T = np.asarray(T_m, dtype=float)
    if np.any(~np.isfinite(w)) or np.any(w <= 0):
        raise CrawlergripError("width must be finite and > 0 m")
    if np.any(~np.isfinite(T)) or np.any(T < 0):
        raise CrawlergripError("T_m must be finite and >= 0 N")
    S = np.broadcast_shapes(w.shape, T.shape)
    shape = (len(db),) + S
    w = np.broadcast_to(w, shape)
    T = np.broadcast_to(T, shape)
    out = _parallel_grasp_paired(db, w, T, crawler, s, theta_c)
    if single:
        out = ParallelGraspResult(
            **{k: (v[0] if isinstance(v, np.ndarray) else v) for k, v in asdict(out).items()}
        )
    return out


def _parallel_grasp_paired(
    db: PairedBatch,
    w: np.ndarray,
    T: np.ndarray,
    crawler: str = "free",
    s: np.ndarray | float | None = None,
    theta_c: np.ndarray | float | None = None,
) -> ParallelGraspResult:
    """:func:`parallel_grasp` on arrays already shaped ``(N,) + S`` (design axis first)."""
    shape = w.shape
    nd = w.ndim
    l_D, rho = db.column("l_D", nd), db.column("tip_radius", nd)
    s_arr = np.broadcast_to(l_D / 2 if s is None else np.asarray(s, dtype=float), shape)
    if np.any(s_arr < 0) or np.any(s_arr > l_D - rho + 1e-12):
        raise CrawlergripError("s must lie on the straight DP face, 0 <= s <= l_D - tip_radius")
    th_c, _ = theta_M_for_face(db, w / 2)
    tc = 0.0
    if crawler == "blocked":
        tc = (
            _contact_theta_c(db, th_c)
            if theta_c is None
            else np.broadcast_to(np.asarray(theta_c, dtype=float), shape)
        )
    rest = kinematics.aperture_parallel(db, np.zeros(shape))
    feasible = w < rest
    # Centred forces.
    centred = _forces_at(db, w, T, 0.0, s_arr, crawler, tc)
    r1c, r2c, okc = centred[0], centred[1], centred[5]
    # Balanced pair: bisection on the offset inside the closing branch of both fingers.
    g = lambda n: db.column(n, nd)  # noqa: E731
    D_hi = g("l_M") / 2 + g("l_P") - g("link_thickness") / 2  # PP horizontal (toggle)
    # The stronger finger closes no further than its MP range allows (or the PP points inwards).
    D_lo = np.maximum(g("l_M") / 2 - g("l_P") - g("link_thickness") / 2, face_distance_min(db, nd - 1))
    span = 1e-9 * g("l_P")
    lo = np.maximum(D_lo - w / 2, w / 2 - D_hi) + span
    hi = np.minimum(D_hi - w / 2, w / 2 - D_lo) - span
    # A free belt with capstan friction: the fingers differ (finger 2 sees the tension after the
    # path's wraps), and in the model's range a balanced pair rarely exists (finger 1's MP reaches
    # its range first). The force is then the mean of the two centred pushes: what a sensor held
    # centred between the fingers reads on average (equal to both without friction).
    centred_mean = crawler == "free" and has_capstan(db)
    if crawler == "free":
        # Identical fingers: the balanced pair is the centred one (d = 0 gives the same numbers).
        d = np.zeros(shape)
        r1, r2, th1, th2, T_s, ok = centred
    else:

        def diff(dd):
            r1, r2, *_ = _forces_at(db, w, T, dd, s_arr, crawler, tc)
            return np.nan_to_num(r1["force"] - r2["force"], nan=0.0, posinf=1e300, neginf=-1e300)

        # Search on the side the stronger finger pushes the object to, from d = 0 to where
        # the weaker finger's PP reaches horizontal (its force grows without bound there).
        f0 = diff(np.zeros(shape))
        lo, hi = np.where(f0 > 0, lo, 0.0), np.where(f0 > 0, 0.0, hi)
        f_lo = diff(lo)
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            f_mid = diff(mid)
            left = np.sign(f_mid) == np.sign(f_lo)
            lo, f_lo = np.where(left, mid, lo), np.where(left, f_mid, f_lo)
            hi = np.where(left, hi, mid)
            if np.all(hi - lo < 1e-13):
                break
        d = 0.5 * (lo + hi)
        r1, r2, th1, th2, T_s, ok = _forces_at(db, w, T, d, s_arr, crawler, tc)
    feasible = feasible & okc
    f1, f2 = r1["force"], r2["force"]
    force = 0.5 * (f1 + f2)
    resid = np.abs(f1 - f2)
    balanced = ok & np.isfinite(force) & (resid <= 1e-6 * np.maximum(1.0, np.abs(force)))
    converged = ~feasible | balanced | (centred_mean & np.isfinite(force))
    force = np.where(balanced | ~feasible | centred_mean, force, np.nan)
    z = lambda a: np.where(feasible, a, 0.0)  # noqa: E731
    holds = (r1["lambda_s"] >= -1e-12) & (r2["lambda_s"] >= -1e-12)
    out = ParallelGraspResult(
        width=np.array(w),
        T_m=np.array(T),
        force_finger1=z(r1c["force"]),
        force_finger2=z(r2c["force"]),
        force=z(force),
        offset=z(d),
        theta_M1=th1,
        theta_M2=th2,
        T_s=np.array(T_s),
        s=np.array(s_arr),
        lambda_s1=r1["lambda_s"],
        lambda_s2=r2["lambda_s"],
        s_min1=r1["s_min"],
        s_min2=r2["s_min"],
        stopper_holds=holds & feasible & (balanced | centred_mean),
        feasible=feasible,
        balanced=balanced | ~feasible,
        residual=np.where(feasible & balanced, resid, 0.0),
        converged=converged,
        crawler=crawler,
    )
    return out
