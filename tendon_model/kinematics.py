"""Planar kinematics of the two fingers: link directions, points, faces, aperture, Jacobians.

Frame: x to the right, y up, origin on the ground under the palm centre. The
MP joints sit at ``(+l_M/2, y_palm)`` (finger 1, right) and ``(-l_M/2, y_palm)``
(finger 2, left, with the crawler). Absolute link directions, measured from +x
counter-clockwise::

    finger 1:  alpha_P1 = theta_ofs - pi/2 - theta_M1      alpha_D1 = alpha_P1 - theta_I1
    finger 2:  alpha_P2 = 3*pi/2 - theta_ofs + theta_M2    alpha_D2 = alpha_P2 + theta_I2

so that at ``theta_M = 0, theta_I = theta_ofs`` (= 2*pi/3) each PP points
outwards 30 degrees above horizontal and each DP hangs straight down.

Links have thickness ``link_thickness`` (t), centred on the joint line. A
link's *inner* face is offset ``t/2`` along its inward normal: the link
direction ``u`` rotated by -90 degrees for finger 1 and by +90 degrees for
finger 2 (towards the hand's centre when the DP hangs down). The DP extends
``l_D`` from the IP to its extreme tip; the tip is a semicircle of radius
``tip_radius`` centred on the axis at ``l_D - tip_radius``.

Broadcasting is that of :mod:`tendon_model.compiled`: ``q`` of shape
``S + (5,)`` with a :class:`~tendon_model.design.GripperDesign` gives shape
``S`` (+ trailing axes); a :class:`~tendon_model.design.DesignBatch` of N
gives ``(N,) + S``. All lengths in m, angles in rad.

Joint ranges (:func:`in_joint_range`, the same ones the simulator enforces as
rotary limit joints): each MP flexes within ``[0, theta_M_max]`` (hard stop at
extension, range stop where a PP would sweep into the palm), and each IP within
``[theta_ofs - theta_M, theta_I_max]``: its lower end is the parallel-link
stopper (the DP vertical), its upper end where the DP meets its own PP.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .design import DesignBatch, GripperDesign
from .errors import CrawlergripError, UnknownKeyError

__all__ = [
    "FingerPoints",
    "link_angles",
    "finger_points",
    "dp_inner_point",
    "pp_inner_point",
    "link_point",
    "aperture",
    "aperture_parallel",
    "fingertip_height",
    "initial_pose",
    "palm_height_for_tip_clearance",
    "contact_jacobian",
    "in_joint_range",
]

Design = GripperDesign | DesignBatch

_SIDES = {"inner": 1.0, "axis": 0.0, "outer": -1.0}


class FingerPoints(NamedTuple):
    """Key points of both fingers, each an array of shape ``(...) + (2,)`` (x, y) in m.

    Attributes
    ----------
    mp1, ip1, tip1 : numpy.ndarray
        Finger 1 (right): MP joint, IP joint, extreme tip on the DP axis.
    mp2, ip2, tip2 : numpy.ndarray
        Finger 2 (left, crawler): the same.
    tip_centre1, tip_centre2 : numpy.ndarray
        Centres of the tip semicircles (``l_D - tip_radius`` from the IP).
    """

    mp1: np.ndarray
    ip1: np.ndarray
    tip1: np.ndarray
    mp2: np.ndarray
    ip2: np.ndarray
    tip2: np.ndarray
    tip_centre1: np.ndarray
    tip_centre2: np.ndarray


def _field(design: Design, name: str, state_ndim: int) -> np.ndarray | float:
    if isinstance(design, GripperDesign):
        return getattr(design, name)
    if isinstance(design, DesignBatch):
        return design.column(name, state_ndim)
    raise CrawlergripError(f"design must be a GripperDesign or a DesignBatch, got {type(design).__name__}")


def _q(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.ndim < 1 or q.shape[-1] != 5:
        raise CrawlergripError(f"q must have shape (..., 5), got {q.shape}")
    return q


def _finger(finger: int) -> int:
    if finger not in (1, 2):
        raise UnknownKeyError("finger", finger, ["1", "2"])
    return finger


def _u(alpha: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(alpha), np.sin(alpha)], axis=-1)


def _inward(u: np.ndarray, finger: int) -> np.ndarray:
    """The link direction rotated -90 deg (finger 1) or +90 deg (finger 2)."""
    if finger == 1:
        return np.stack([u[..., 1], -u[..., 0]], axis=-1)
    return np.stack([-u[..., 1], u[..., 0]], axis=-1)


def _perp(v: np.ndarray) -> np.ndarray:
    """``v`` rotated +90 degrees (d/dalpha of a vector turning with alpha)."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def link_angles(design: Design, q: np.ndarray) -> np.ndarray:
    """Absolute link directions from +x, counter-clockwise.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s) (only ``theta_ofs`` is used).
    q : array_like, shape S + (5,)
        States, rad and m.

    Returns
    -------
    numpy.ndarray, shape S + (4,) or (N,) + S + (4,)
        (alpha_P1, alpha_D1, alpha_P2, alpha_D2), rad.
    """
    q = _q(q)
    th = _field(design, "theta_ofs", q.ndim - 1)
    aP1 = th - np.pi / 2 - q[..., 0]
    aD1 = aP1 - q[..., 1]
    aP2 = 1.5 * np.pi - th + q[..., 2]
    aD2 = aP2 + q[..., 3]
    return np.stack(np.broadcast_arrays(aP1, aD1, aP2, aD2), axis=-1)


def _mp(
    design: Design, shape: tuple[int, ...], finger: int, y_palm: np.ndarray | float, state_ndim: int
) -> np.ndarray:
    half = np.asarray(_field(design, "l_M", state_ndim)) / 2
    x = half if finger == 1 else -half
    x, y = np.broadcast_arrays(x, y_palm)
    out = np.stack([x, y], axis=-1)
    return np.broadcast_to(out, np.broadcast_shapes(out.shape, shape + (2,)))


def _frames(design: Design, q: np.ndarray, finger: int, y_palm: np.ndarray | float):
    """(mp, ip, u_P, u_D) of one finger, broadcast to the result shape."""
    nd = q.ndim - 1
    # This finger's two angles of link_angles (the same expressions, without the other finger's).
    th = _field(design, "theta_ofs", nd)
    if finger == 1:
        aP = th - np.pi / 2 - q[..., 0]
        aD = aP - q[..., 1]
    else:
        aP = 1.5 * np.pi - th + q[..., 2]
        aD = aP + q[..., 3]
    uP, uD = _u(aP), _u(aD)
    l_P = np.asarray(_field(design, "l_P", nd))[..., None]
    mp = _mp(design, aP.shape, finger, np.asarray(y_palm, dtype=float), nd)
    ip = mp + l_P * uP
    return mp, ip, uP, uD


def finger_points(design: Design, q: np.ndarray, y_palm: np.ndarray | float = 0.0) -> FingerPoints:
    """Joint and tip positions of both fingers.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s).
    q : array_like, shape S + (5,)
        States, rad and m.
    y_palm : float or array_like, optional
        Height of the MP joints above the ground, m (broadcasts against ``S``).

    Returns
    -------
    FingerPoints
        Arrays of shape S + (2,) or (N,) + S + (2,), m.
    """
    q = _q(q)
    nd = q.ndim - 1
    l_D = np.asarray(_field(design, "l_D", nd))[..., None]
    rho = np.asarray(_field(design, "tip_radius", nd))[..., None]
    pts = []
    for f in (1, 2):
        mp, ip, _, uD = _frames(design, q, f, y_palm)
        pts.append((mp, ip, ip + l_D * uD, ip + (l_D - rho) * uD))
    (m1, i1, t1, c1), (m2, i2, t2, c2) = pts
    return FingerPoints(m1, i1, t1, m2, i2, t2, c1, c2)


def link_point(
    design: Design,
    q: np.ndarray,
    finger: int,
    link: str,
    s: np.ndarray | float,
    side: str = "inner",
    y_palm: np.ndarray | float = 0.0,
) -> np.ndarray:
    """A point on a link face at distance ``s`` along the link from its proximal joint.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s).
    q : array_like, shape S + (5,)
        States, rad and m.
    finger : {1, 2}
        Finger 1 (right) or 2 (left, crawler).
    link : {"P", "D"}
        Proximal (from the MP) or distal (from the IP) phalanx.
    s : float or array_like
        Distance along the link, m (broadcasts against ``S``).
    side : {"inner", "axis", "outer"}
        Face: offset ``+t/2``, ``0`` or ``-t/2`` along the inward normal.
    y_palm : float or array_like, optional
        Palm height, m.

    Returns
    -------
    numpy.ndarray, shape S + (2,) or (N,) + S + (2,)
        (x, y), m.
    """
    q = _q(q)
    f = _finger(finger)
    if side not in _SIDES:
        raise UnknownKeyError("link side", side, list(_SIDES))
    if link not in ("P", "D"):
        raise UnknownKeyError("link", link, ["P", "D"])
    return _link_point_at(design, _frames(design, q, f, y_palm), q.ndim - 1, f, link, s, side)


def _link_point_at(design: Design, frames, nd: int, finger: int, link: str, s, side: str) -> np.ndarray:
    """:func:`link_point` from the finger's :func:`_frames` (arguments already checked)."""
    return _link_points_at(design, frames, nd, finger, link, (s,), side)[0]


def _link_points_at(
    design: Design, frames, nd: int, finger: int, link: str, ss, side: str
) -> list[np.ndarray]:
    """:func:`link_point` at each distance of ``ss`` on one face, the face offset computed once."""
    mp, ip, uP, uD = frames
    half_t = np.asarray(_field(design, "link_thickness", nd))[..., None] / 2
    base, u = (mp, uP) if link == "P" else (ip, uD)
    off = _SIDES[side] * half_t * _inward(u, finger)
    return [base + np.asarray(s, dtype=float)[..., None] * u + off for s in ss]


def dp_inner_point(
    design: Design, q: np.ndarray, finger: int, s: np.ndarray | float, y_palm: np.ndarray | float = 0.0
) -> np.ndarray:
    """Point on the DP inner face at distance ``s`` (m) from the IP along the DP, shape (..., 2), m."""
    return link_point(design, q, finger, "D", s, "inner", y_palm)


def pp_inner_point(
    design: Design, q: np.ndarray, finger: int, s: np.ndarray | float, y_palm: np.ndarray | float = 0.0
) -> np.ndarray:
    """Point on the PP inner face at distance ``s`` (m) from the MP along the PP, shape (..., 2), m."""
    return link_point(design, q, finger, "P", s, "inner", y_palm)


def _point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=-1) / np.maximum(np.sum(ab * ab, axis=-1), 1e-300), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _segments_intersect(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    d1, d2 = _cross(b - a, c - a), _cross(b - a, d - a)
    d3, d4 = _cross(d - c, a - c), _cross(d - c, b - c)
    return (d1 * d2 < 0) & (d3 * d4 < 0)


def aperture(design: Design, q: np.ndarray) -> np.ndarray:
    """Minimum distance between the two DP inner faces, m.

    Each inner face is the straight segment from the IP (``s = 0``) to where
    the tip arc begins (``s = l_D - tip_radius``), offset ``t/2`` inwards.
    Crossed faces give 0.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s).
    q : array_like, shape S + (5,)
        States, rad and m.

    Returns
    -------
    numpy.ndarray, shape S or (N,) + S
        Distance, m (>= 0).
    """
    q = _q(q)
    nd = q.ndim - 1
    s_end = np.asarray(_field(design, "l_D", nd)) - np.asarray(_field(design, "tip_radius", nd))
    a, b = dp_inner_point(design, q, 1, 0.0), dp_inner_point(design, q, 1, s_end)
    c, d = dp_inner_point(design, q, 2, 0.0), dp_inner_point(design, q, 2, s_end)
    dist = np.minimum(
        np.minimum(_point_segment_distance(a, c, d), _point_segment_distance(b, c, d)),
        np.minimum(_point_segment_distance(c, a, b), _point_segment_distance(d, a, b)),
    )
    return np.where(_segments_intersect(a, b, c, d), 0.0, dist)


def aperture_parallel(design: Design, theta_M: np.ndarray | float) -> np.ndarray:
    """Gap between the DP inner faces in the parallel posture, closed form, m.

    In the parallel posture (``theta_I = theta_ofs - theta_M`` on both
    fingers) the DPs are vertical and the gap is
    ``l_M + 2*l_P*cos(theta_ofs - pi/2 - theta_M) - t``. Negative values mean
    the faces have crossed (unlike :func:`aperture`, which is a distance).

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s).
    theta_M : float or array_like, shape S
        MP flexion of both fingers, rad.

    Returns
    -------
    numpy.ndarray, shape S or (N,) + S
        Signed gap, m.
    """
    th = np.asarray(theta_M, dtype=float)
    nd = th.ndim
    g = lambda n: np.asarray(_field(design, n, nd))  # noqa: E731
    return g("l_M") + 2 * g("l_P") * np.cos(g("theta_ofs") - np.pi / 2 - th) - g("link_thickness")


def fingertip_height(design: Design, q: np.ndarray, y_palm: np.ndarray | float = 0.0) -> np.ndarray:
    """Height of the lowest point of each DP, including its tip arc, m.

    The DP outline is the rectangle of thickness ``t`` from the IP to the arc
    centre, closed by the tip semicircle of radius ``tip_radius`` on the
    distal side.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s).
    q : array_like, shape S + (5,)
        States, rad and m.
    y_palm : float or array_like, optional
        Palm height, m.

    Returns
    -------
    numpy.ndarray, shape S + (2,) or (N,) + S + (2,)
        Lowest y of finger 1's and finger 2's DP, m.
    """
    q = _q(q)
    nd = q.ndim - 1
    half_t = np.asarray(_field(design, "link_thickness", nd)) / 2
    rho = np.asarray(_field(design, "tip_radius", nd))
    l_D = np.asarray(_field(design, "l_D", nd))
    out = []
    for f in (1, 2):
        _, ip, _, uD = _frames(design, q, f, y_palm)
        n = _inward(uD, f)
        c = ip + (l_D - rho)[..., None] * uD
        ys = [(ip + sgn * half_t[..., None] * n)[..., 1] for sgn in (1, -1)] + [
            (c + sgn * half_t[..., None] * n)[..., 1] for sgn in (1, -1)
        ]
        # Arc points c + rho*(cos(phi) u + sin(phi) n), |phi| <= pi/2: the arc's
        # lowest point is straight below c when the arc faces down, else an end.
        arc_low = np.where(
            uD[..., 1] <= 0,
            c[..., 1] - rho,
            np.minimum(c[..., 1] + rho * n[..., 1], c[..., 1] - rho * n[..., 1]),
        )
        low = arc_low
        for y in ys:
            low = np.minimum(low, y)
        out.append(low)
    return np.stack(np.broadcast_arrays(*out), axis=-1)


def initial_pose(design: Design) -> np.ndarray:
    """The start state: theta_M = 0, theta_I = theta_ofs, theta_c = 0.

    Returns
    -------
    numpy.ndarray, shape (5,) or (N, 5)
        State (rad, rad, rad, rad, m).
    """
    th = np.asarray(design.theta_ofs, dtype=float)
    z = np.zeros_like(th)
    return np.stack([z, th, z, th, z], axis=-1)


def palm_height_for_tip_clearance(design: Design, q: np.ndarray, clearance: float | np.ndarray) -> np.ndarray:
    """Palm height that puts the lower fingertip ``clearance`` above the ground, m.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s).
    q : array_like, shape S + (5,)
        States, rad and m.
    clearance : float or array_like
        Wanted height of the lowest DP point, m.

    Returns
    -------
    numpy.ndarray, shape S or (N,) + S
        ``y_palm``, m.
    """
    low = fingertip_height(design, q, 0.0).min(axis=-1)
    return np.asarray(clearance, dtype=float) - low


def contact_jacobian(
    design: Design, q: np.ndarray, finger: int, link: str, s: np.ndarray | float, side: str = "inner"
) -> np.ndarray:
    """Jacobian of a link point with respect to that finger's (theta_M, theta_I).

    For a contact force ``f`` (N, world frame) at the point, the joint torques
    are ``J^T f`` (N m).

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s).
    q : array_like, shape S + (5,)
        States, rad and m.
    finger : {1, 2}
        Which finger.
    link : {"P", "D"}
        Proximal or distal phalanx.
    s : float or array_like
        Distance along the link from its proximal joint, m.
    side : {"inner", "axis", "outer"}
        Face of the point (see :func:`link_point`).

    Returns
    -------
    numpy.ndarray, shape S + (2, 2) or (N,) + S + (2, 2)
        ``J[..., i, j] = d p_i / d theta_j`` with ``j = 0`` the MP and ``j = 1`` the IP, m/rad.
    """
    q = _q(q)
    f = _finger(finger)
    if side not in _SIDES:
        raise UnknownKeyError("link side", side, list(_SIDES))
    if link not in ("P", "D"):
        raise UnknownKeyError("link", link, ["P", "D"])
    return _contact_jacobian_at(design, _frames(design, q, f, 0.0), q.ndim - 1, f, link, s, side)


def _contact_jacobian_at(design: Design, frames, nd: int, f: int, link: str, s, side: str) -> np.ndarray:
    """:func:`contact_jacobian` from the finger's :func:`_frames` at ``y_palm = 0`` (arguments checked)."""
    return _jacobian_of_point(_link_point_at(design, frames, nd, f, link, s, side), frames, f, link)


def _jacobian_of_point(p: np.ndarray, frames, f: int, link: str) -> np.ndarray:
    """:func:`contact_jacobian` of the link point ``p`` (m) from the finger's :func:`_frames` (palm at 0)."""
    mp, ip = frames[0], frames[1]
    # d(alpha)/d(theta) is -1 on finger 1 and +1 on finger 2 for every link
    # downstream of the joint; a point turning with alpha moves by perp(r).
    sgn = -1.0 if f == 1 else 1.0
    dM = sgn * _perp(p - mp)
    dI = sgn * _perp(p - ip) if link == "D" else np.zeros_like(dM)
    return np.stack([dM, dI], axis=-1)


def in_joint_range(design: Design, q: np.ndarray, tol: float = 1e-9, stopper: bool = True) -> np.ndarray:
    """Whether every joint of both fingers lies inside the mechanism's range.

    The ranges are ``0 <= theta_M <= theta_M_max`` at each MP and
    ``theta_I <= theta_I_max`` at each IP, plus (with ``stopper``) the
    parallel-link stopper ``theta_M + theta_I >= theta_ofs`` (the DP does not
    turn outwards past vertical). The simulator enforces the same limits.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s) (``theta_ofs``, ``theta_M_max`` and ``theta_I_max`` are used).
    q : array_like, shape S + (5,)
        States, rad and m.
    tol : float
        Angles within ``tol`` rad outside a limit still count as inside (on the stop).
    stopper : bool
        Also require the stopper condition.

    Returns
    -------
    numpy.ndarray of bool, shape S or (N,) + S
    """
    q = _q(q)
    nd = q.ndim - 1
    th = _field(design, "theta_ofs", nd)
    m_max = _field(design, "theta_M_max", nd)
    i_max = _field(design, "theta_I_max", nd)
    ok = np.ones(np.broadcast_shapes(q.shape[:-1], np.shape(th)), dtype=bool)
    for m, i in ((0, 1), (2, 3)):
        tM, tI = q[..., m], q[..., i]
        ok &= (tM >= -tol) & (tM <= m_max + tol) & (tI <= i_max + tol)
        if stopper:
            ok &= tM + tI - th >= -tol
    return ok
