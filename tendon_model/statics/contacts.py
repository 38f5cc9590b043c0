"""Contact forces of an enveloping grasp, and the map of where a grasp holds or ejects.

A contact is a point on a link's inner face (:class:`Contact`: finger, link
``"P"`` or ``"D"``, distance ``s`` from the link's proximal joint). The object
pushes the finger along minus the face's inward normal ``n`` with a normal
force ``f >= 0`` (frictionless contacts, the classic underactuated-finger
analysis). Per finger, the joint balance is::

    Q(q) + sum_c J_c^T (-f_c n_c) + reactions = 0

with ``Q`` the tendon (eq. 1) plus spring torques, ``J_c`` from
:func:`tendon_model.kinematics.contact_jacobian`, and reactions of the stops
that are *on* (the stopper when ``phi = 0``, the MP stop when ``theta_M = 0``,
and the range stops when ``theta_M = theta_M_max`` or ``theta_I = theta_I_max``).
The unknowns (contact forces and reactions of stops that are on) must number
two per finger, the finger's two joints. A required force or reaction below
zero means that equilibrium does not exist: a negative DP force is the
*ejection* of the object, a negative PP force the PP lifting off.

Postures outside the joint ranges (:func:`tendon_model.kinematics.in_joint_range`,
the simulator's limits) are flagged, ``in_range=False``, and never count as
stable; :func:`grasp_state_map` gives them the state ``"out_of_range"``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from .. import kinematics
from ..design import DesignBatch, GripperDesign
from ..errors import CrawlergripError, UnknownKeyError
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
from .problem import check_crawler

__all__ = ["Contact", "ContactForces", "contact_forces", "GraspStateMap", "grasp_state_map", "GRASP_STATES"]

#: State codes of :class:`GraspStateMap`.
GRASP_STATES: dict[int, str] = {
    0: "stable",
    1: "ejects",
    2: "pp_lifts",
    3: "both_negative",
    4: "out_of_range",
}


@dataclass(frozen=True)
class Contact:
    """A contact on a link's inner face.

    Attributes
    ----------
    finger : int
        1 (right) or 2 (left, crawler).
    link : str
        "P" (proximal phalanx) or "D" (distal phalanx).
    s : float or numpy.ndarray
        Distance along the link from its proximal joint, m.
    """

    finger: int
    link: str
    s: float | np.ndarray


@dataclass
class ContactForces:
    """Normal forces of given contacts; arrays ``S`` (one design) or ``(N,) + S``, SI.

    Attributes
    ----------
    forces : numpy.ndarray, (..., C)
        Normal force at each contact, N (in the order given).
    lambda_stopper, lambda_mp : numpy.ndarray, (..., 2)
        Reactions of stops that are on, per finger, N m (0 where off).
    lambda_mp_max, lambda_ip_max : numpy.ndarray, (..., 2)
        Reactions of the MP and IP range stops that are on (``theta_M = theta_M_max``,
        ``theta_I = theta_I_max``), per finger, N m (0 where off; >= 0 holds the joint).
    in_range : numpy.ndarray of bool
        The posture lies inside the joint ranges (within ``tol``).
    stable : numpy.ndarray of bool
        The posture is in range and every force and reaction >= 0.
    ejects : numpy.ndarray of bool
        Some DP force < 0.
    residual : numpy.ndarray
        Max |joint balance| after solving, N m.
    """

    forces: np.ndarray
    lambda_stopper: np.ndarray
    lambda_mp: np.ndarray
    lambda_mp_max: np.ndarray
    lambda_ip_max: np.ndarray
    in_range: np.ndarray
    stable: np.ndarray
    ejects: np.ndarray
    residual: np.ndarray

    def to_dict(self) -> dict[str, np.ndarray]:
        """Fields as a dict of arrays."""
        return asdict(self)


def _normal(db: PairedBatch, q: np.ndarray, finger: int, link: str, frames=None) -> np.ndarray:
    """Inward unit normal of a link's inner face, shape ``q.shape[:-1] + (2,)``.

    ``frames``: the finger's ``kinematics._frames`` at ``q`` (palm at 0), if already computed.
    """
    fr = kinematics._frames(db, q, finger, 0.0) if frames is None else frames
    nd = q.ndim - 1
    a = kinematics._link_point_at(db, fr, nd, finger, link, 0.0, "inner")
    return _normal_of(a, kinematics._link_point_at(db, fr, nd, finger, link, 0.0, "axis"))


def _normal_of(inner: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Unit vector from a face's axis point to its inner point (:func:`_normal`)."""
    d = inner - axis
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def _torques(db: PairedBatch, q: np.ndarray, T_m, crawler: str) -> np.ndarray:
    T_s = free_tension(db, q, T_m) if crawler == "free" else slider(db, q).T_s
    return act(db, q, T_m, T_s)[..., :4] + springs(db, q)


def contact_forces(
    design: GripperDesign | DesignBatch,
    q: np.ndarray,
    contacts: Sequence[Contact],
    T_m: np.ndarray | float,
    crawler: str = "free",
    tol: float = 1e-9,
) -> ContactForces:
    """Normal forces that hold the fingers at posture ``q`` with the given contacts.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s).
    q : array_like, shape S + (5,) or (N,) + S' + (5,)
        Posture (rad, m). With a batch, the first axis pairs with the designs.
    contacts : sequence of Contact
        Up to two per finger; each ``s`` broadcasts against the state shape.
    T_m : float or array_like
        Motor-side tension, N.
    crawler : {"free", "blocked"}
        ``T_s = T_m``, or ``T_s`` from the slider law at ``q`` (belt held at ``q[..., 4]``).
    tol : float
        A stop counts as on within ``tol`` rad of it, and the posture as in range
        within ``tol`` rad of the joint ranges.

    Returns
    -------
    ContactForces
    """
    check_crawler(crawler)
    db, single = as_paired(design)
    q = np.asarray(q, dtype=float)
    if single:
        q = q[None]
    if q.shape[0] != len(db) or q.shape[-1] != 5:
        raise CrawlergripError(f"q must have shape (N, ..., 5) with N = {len(db)}, got {q.shape}")
    for c in contacts:
        if c.finger not in (1, 2):
            raise UnknownKeyError("finger", c.finger, ["1", "2"])
        if c.link not in ("P", "D"):
            raise UnknownKeyError("link", c.link, ["P", "D"])
    S = q.shape[:-1]
    nd = len(S)
    tau = _torques(db, q, np.asarray(T_m, dtype=float), crawler)
    th = db.column("theta_ofs", nd)
    m_max, i_max = db.column("theta_M_max", nd), db.column("theta_I_max", nd)
    C = len(contacts)
    forces = np.zeros(S + (C,))
    # Reactions of the stops, per finger: stopper, MP stop, MP range stop, IP range stop.
    lam = np.zeros(S + (4, 2))
    resid = np.zeros(S)
    for k, finger in enumerate((1, 2)):
        idx = [i for i, c in enumerate(contacts) if c.finger == finger]
        if not idx:
            continue
        j = 0 if finger == 1 else 2
        # Stops that are on, and the generalized force of a unit reaction of each (MP, IP).
        on = np.stack(
            np.broadcast_arrays(
                np.abs(q[..., j] + q[..., j + 1] - th) <= tol,
                np.abs(q[..., j]) <= tol,
                np.abs(q[..., j] - m_max) <= tol,
                np.abs(q[..., j + 1] - i_max) <= tol,
            ),
            axis=-1,
        )
        stop_cols = np.array([[1.0, 1.0], [1.0, 0.0], [-1.0, 0.0], [0.0, -1.0]])
        cols = []
        for i in idx:
            c = contacts[i]
            J = kinematics.contact_jacobian(db, q, finger, c.link, c.s)
            n = _normal(db, q, finger, c.link)
            cols.append(-np.einsum("...ij,...i->...j", J, n))  # generalized force per newton
        n_unknown = len(idx) + on.sum(axis=-1)
        if np.any(n_unknown != 2):
            raise CrawlergripError(
                f"finger {finger}: contacts plus stops that are on must give exactly 2 unknowns "
                f"(got {int(n_unknown.min())}..{int(n_unknown.max())}); add or remove a contact"
            )
        # Build the 2x2 system column by column: contacts first, then the stop that is on.
        A = np.zeros(S + (2, 2))
        for m, col in enumerate(cols):
            A[..., :, m] = col
        which = np.argmax(on, axis=-1)
        if len(cols) == 1:
            A[..., :, 1] = stop_cols[which]
        b = -tau[..., j : j + 2]
        x = np.linalg.solve(A, b[..., None])[..., 0]
        for m, i in enumerate(idx):
            forces[..., i] = x[..., m]
        if len(cols) == 1:
            for r in range(4):
                lam[..., r, k] = np.where(which == r, x[..., 1], 0.0)
        resid = np.maximum(resid, np.abs(np.einsum("...ij,...j->...i", A, x) - b).max(-1))
    is_dp = np.array([c.link == "D" for c in contacts])
    ejects = np.any((forces < -1e-12) & is_dp, axis=-1)
    in_range = np.broadcast_to(kinematics.in_joint_range(db, q, tol=tol), S)
    stable = in_range & np.all(forces >= -1e-12, axis=-1) & np.all(lam >= -1e-12, axis=(-2, -1))
    out = ContactForces(
        forces=forces,
        lambda_stopper=lam[..., 0, :],
        lambda_mp=lam[..., 1, :],
        lambda_mp_max=lam[..., 2, :],
        lambda_ip_max=lam[..., 3, :],
        in_range=in_range,
        stable=stable,
        ejects=ejects,
        residual=resid,
    )
    if single:
        out = ContactForces(**{k: v[0] for k, v in asdict(out).items()})
    return out


@dataclass
class GraspStateMap:
    """Where an enveloping grasp (one PP and one DP contact per finger) holds.

    Arrays have shape ``(N, n_theta, n_phi, n_sP, n_sD)`` (``(N,)`` dropped for a
    single design) over the grid axes; SI units.

    Attributes
    ----------
    theta_M, phi : numpy.ndarray
        Grid of MP flexion and of the DP's tilt past parallel ``phi = theta_M + theta_I - theta_ofs``, rad.
    s_P, s_D : numpy.ndarray
        Contact positions as fractions of ``l_P`` and ``l_D``.
    force_P, force_D : numpy.ndarray
        Normal forces on finger ``finger``'s PP and DP, N.
    state : numpy.ndarray of int
        :data:`GRASP_STATES` code; 4 (``"out_of_range"``) where the posture leaves the
        joint ranges (:func:`tendon_model.kinematics.in_joint_range`), whatever the forces.
    in_range : numpy.ndarray of bool
        The posture is inside the joint ranges, same shape as ``state``.
    stable_fraction : numpy.ndarray
        Fraction of the in-range part of the map that is stable, per design (0 if no
        posture of the grid is in range).
    T_m : float
        Tension used, N.
    finger : int
    residual : numpy.ndarray
        Max joint-balance residual, N m.
    """

    theta_M: np.ndarray
    phi: np.ndarray
    s_P: np.ndarray
    s_D: np.ndarray
    force_P: np.ndarray
    force_D: np.ndarray
    state: np.ndarray
    in_range: np.ndarray
    stable_fraction: np.ndarray
    T_m: float
    finger: int
    residual: np.ndarray

    def to_dict(self) -> dict:
        """Fields as a dict of arrays."""
        return asdict(self)


#: Default grid of the grasp-state map: MP angles and DP tilts (rad), contact fractions.
DEFAULT_MAP_GRID: dict[str, tuple[float, ...]] = {
    "theta_M": tuple(np.radians([60.0, 80.0, 100.0, 120.0])),
    "phi": tuple(np.radians([15.0, 40.0, 65.0])),
    "s_P": (0.3, 0.55, 0.8),
    "s_D": (0.25, 0.5, 0.75),
}


def grasp_state_map(
    design: GripperDesign | DesignBatch,
    T_m: float | None = None,
    finger: int = 1,
    crawler: str = "free",
    theta_M: Sequence[float] | None = None,
    phi: Sequence[float] | None = None,
    s_P: Sequence[float] | None = None,
    s_D: Sequence[float] | None = None,
    chunk: int = 4096,
) -> GraspStateMap:
    """Contact forces of an enveloping grasp over closing configurations and contact positions.

    For each posture (``theta_M``, DP tilt ``phi`` > 0 past parallel, so the
    stopper is off) and each pair of contact positions (``s_P`` along the PP,
    ``s_D`` along the DP's straight face, as fractions), solve the two
    normal forces of :func:`contact_forces` at tension ``T_m``.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s).
    T_m : float, optional
        Tension, N (default: each design's ``T_max``).
    finger : {1, 2}
        Which finger (identical with a free crawler).
    crawler : {"free", "blocked"}
        As in :func:`contact_forces`; "blocked" holds the belt at 0.
    theta_M, phi : sequence of float, optional
        Grid, rad (defaults :data:`DEFAULT_MAP_GRID`). ``phi`` must be > 0.
    s_P, s_D : sequence of float, optional
        Contact fractions in (0, 1]; ``s_D`` is a fraction of ``l_D - tip_radius``.
    chunk : int
        Designs per evaluation block (bounds memory).

    Returns
    -------
    GraspStateMap
    """
    check_crawler(crawler)
    if finger not in (1, 2):
        raise UnknownKeyError("finger", finger, ["1", "2"])
    db, single = as_paired(design)
    g = DEFAULT_MAP_GRID
    tM = np.asarray(g["theta_M"] if theta_M is None else theta_M, dtype=float)
    ph = np.asarray(g["phi"] if phi is None else phi, dtype=float)
    sP = np.asarray(g["s_P"] if s_P is None else s_P, dtype=float)
    sD = np.asarray(g["s_D"] if s_D is None else s_D, dtype=float)
    if np.any(ph <= 0):
        raise CrawlergripError("phi must be > 0 rad (the map is of postures off the stopper)")
    for name, a in (("s_P", sP), ("s_D", sD)):
        if np.any(a <= 0) or np.any(a > 1):
            raise CrawlergripError(f"{name} fractions must lie in (0, 1]")
    TH, PH = np.meshgrid(tM, ph, indexing="ij")
    fP_all, fD_all, res_all, ok_all = [], [], [], []
    for start in range(0, len(db), chunk):
        sub = db.take(np.arange(start, min(start + chunk, len(db))))
        fP, fD, res, ok = _map_block(sub, TH, PH, sP, sD, T_m, finger, crawler)
        fP_all.append(fP)
        fD_all.append(fD)
        res_all.append(res)
        ok_all.append(ok)
    fP, fD, res = (np.concatenate(a, axis=0) for a in (fP_all, fD_all, res_all))
    in_range = np.broadcast_to(np.concatenate(ok_all, axis=0), fP.shape)
    state = _state_codes(fP, fD, in_range)
    frac = _stable_fraction(*_counts(state, in_range, len(db)))
    Tval = float("nan") if T_m is None else float(T_m)
    out = GraspStateMap(tM, ph, sP, sD, fP, fD, state, in_range, frac, Tval, finger, res)
    if single:
        out = GraspStateMap(
            tM,
            ph,
            sP,
            sD,
            fP[0],
            fD[0],
            state[0],
            in_range[0],
            frac[0],
            float(db.T_max[0]) if T_m is None else float(T_m),
            finger,
            res[0],
        )
    return out


def _map_block(sub: PairedBatch, TH, PH, sP, sD, T_m, finger: int, crawler: str, residual: bool = True):
    """Forces of :func:`grasp_state_map` for one block of designs.

    Returns ``(fP, fD, res, ok)``: the PP and DP forces (N) and the residual (N m, None
    unless ``residual``), shape ``(n,) + TH.shape + (n_sP, n_sD)``, and whether each
    posture is in the joint ranges, shape ``(n,) + TH.shape + (1, 1)``.
    """
    # The generalized force of a unit normal force, J(s)^T n, is affine in s (the
    # point slides along a straight face with a fixed normal), so evaluate it at
    # s = 0 and s = 1 m per posture and interpolate: exact, and cheap.
    n = len(sub)
    j = 0 if finger == 1 else 2
    col = lambda name, nd=3: sub.column(name, nd)  # noqa: E731
    thI = col("theta_ofs") - TH + PH
    z = np.zeros((n,) + TH.shape + (5,))
    z[..., 0] = z[..., 2] = TH
    z[..., 1] = z[..., 3] = thI
    ok = kinematics.in_joint_range(sub, z)[..., None, None]
    T = col("T_max") if T_m is None else np.asarray(T_m, dtype=float)
    if finger == 1 and crawler == "free" and not has_capstan(sub):
        # Finger 1 alone, T_s = T_m: the same numbers as _torques(...)[..., 0:2].
        fcols = (TH, thI, 0.0, 0.0, 0.0) if sub.flag("finger1") else (TH, thI, TH, thI, 0.0)
        a, sp_t = act_terms(sub, fcols, T, T, 3), spring_terms(sub, fcols, 3)
        tau = [np.broadcast_to(np.asarray(a[k] + sp_t[k], dtype=float), z.shape[:-1]) for k in (0, 1)]
    else:
        tau = _torques(sub, z, T, crawler)[..., j : j + 2]
        tau = [tau[..., 0], tau[..., 1]]
    frames = kinematics._frames(sub, z, finger, 0.0)
    cols = {}
    for link in ("P", "D"):
        # The inner-face points at s = 0 and 1 m; the first also gives the normal.
        p0, p1 = kinematics._link_points_at(sub, frames, 3, finger, link, (0.0, 1.0), "inner")
        (pa,) = kinematics._link_points_at(sub, frames, 3, finger, link, (0.0,), "axis")
        nrm = _normal_of(p0, pa)
        c0, c1 = (
            -np.einsum("...ij,...i->...j", kinematics._jacobian_of_point(p, frames, finger, link), nrm)
            for p in (p0, p1)
        )
        cols[link] = (c0, c1 - c0)
    L_P = col("l_P")[..., None]
    L_D = (col("l_D") - col("tip_radius"))[..., None]
    sp_ = (sP[None, None, None, :] * L_P)[..., :, None]  # (n,1,1,nsP,1)
    sd_ = (sD[None, None, None, :] * L_D)[..., None, :]  # (n,1,1,1,nsD)
    e = lambda a: a[..., None, None]  # noqa: E731
    aP0, aP1 = (
        e(cols["P"][0][..., 0]) + sp_ * e(cols["P"][1][..., 0]),
        e(cols["P"][0][..., 1]) + sp_ * e(cols["P"][1][..., 1]),
    )
    aD0, aD1 = (
        e(cols["D"][0][..., 0]) + sd_ * e(cols["D"][1][..., 0]),
        e(cols["D"][0][..., 1]) + sd_ * e(cols["D"][1][..., 1]),
    )
    bM, bI = -e(tau[0]), -e(tau[1])
    # det = aP0*aD1 - aD0*aP1, fP = (bM*aD1 - aD0*bI)/det, fD = (aP0*bI - aP1*bM)/det,
    # with two full-size buffers (the numerators have one contact axis only).
    det = np.multiply(aP0, aD1)
    fP = np.multiply(aD0, aP1)
    np.subtract(det, fP, out=det)
    np.divide(bM * aD1 - aD0 * bI, det, out=fP)
    fD = np.divide(aP0 * bI - aP1 * bM, det, out=det)
    res = None
    if residual:
        res = np.maximum(np.abs(aP0 * fP + aD0 * fD - bM), np.abs(aP1 * fP + aD1 * fD - bI))
    return fP, fD, res, ok


def ejection_free_fraction(db: PairedBatch, chunk: int = 4096) -> np.ndarray:
    """``grasp_state_map(db).stable_fraction`` without assembling the map.

    Default grid (:data:`DEFAULT_MAP_GRID`), each design's ``T_max``, finger 1, free crawler.

    Parameters
    ----------
    db : PairedBatch
        The designs.
    chunk : int
        Designs per evaluation block (bounds memory).

    Returns
    -------
    numpy.ndarray, shape (N,)
        Per design, the fraction of the in-range grid entries whose two contact
        forces are both non-negative (0 if none is in range), dimensionless; the
        same numbers as :func:`grasp_state_map`.
    """
    g = DEFAULT_MAP_GRID
    TH, PH = np.meshgrid(np.asarray(g["theta_M"]), np.asarray(g["phi"]), indexing="ij")
    sP, sD = np.asarray(g["s_P"]), np.asarray(g["s_D"])
    n_in, n_stable = [], []
    for start in range(0, len(db), chunk):
        sub = db.take(np.arange(start, min(start + chunk, len(db))))
        fP, fD, _, ok = _map_block(sub, TH, PH, sP, sD, None, 1, "free", residual=False)
        in_range = np.broadcast_to(ok, fP.shape)
        ni, ns = _counts(_state_codes(fP, fD, in_range), in_range, len(sub))
        n_in.append(ni)
        n_stable.append(ns)
    return _stable_fraction(np.concatenate(n_in), np.concatenate(n_stable))


def _state_codes(fP: np.ndarray, fD: np.ndarray, in_range: np.ndarray) -> np.ndarray:
    """The :data:`GRASP_STATES` code of each map entry, from its two contact forces and its range flag."""
    state = np.where(fD < 0, np.where(fP < 0, 3, 1), np.where(fP < 0, 2, 0))
    return np.where(in_range, state, 4).astype(np.int8)


def _counts(state: np.ndarray, in_range: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Per design (first axis, ``n`` designs): in-range entries and stable (code 0) entries."""
    return in_range.reshape(n, -1).sum(axis=1), (state == 0).reshape(n, -1).sum(axis=1)


def _stable_fraction(n_in: np.ndarray, n_stable: np.ndarray) -> np.ndarray:
    """Stable entries over in-range entries per design, 0 where none is in range."""
    return np.where(n_in > 0, n_stable / np.maximum(n_in, 1), 0.0)
