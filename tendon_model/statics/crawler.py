"""Crawler capacity: the band of motor tension in which the belt draws a pinched object in.

Setting: an object of width ``w`` pinched in a parallel grasp (both DPs on
their stoppers, contacts on the DP faces), centred between the fingers. The belt on finger 2 can only move
if the slider moves, i.e. in mode (b), where the slider-side tension is
``T_s = T_pt + k_s*x_s``. The belt's force balance then makes the force it
applies to the object ``T_m - T_s``. Criterion (``F1``, ``F2`` the normal
forces of finger 1 and of the belt-carrying finger 2 at ``(T_m, T_s)``, the
object sliding along finger 1's face):

* the belt force beats what resists the motion: ``T_m - T_s >= mu_f*F1 + W``
  (``W``: the object's weight when drawing it upwards, default 0);
* the belt can transmit that force without slipping: ``mu_f*F1 + W <= mu_b*F2``.

Drawing in starts (slider leaves its rest, ``T_s = T_pt``) at ``T_low``, the
root of ``T_m - T_pt = mu_f*F1(T_m) + W`` (no earlier than the tension at
which free closing brings the faces to the object), and the slider then
advances with ``T_m`` until it reaches its end at ``T_high``, the root of
``T_m - T_pt - k_s*x_max = mu_f*F1(T_m) + W``. At the centred posture the
forces are affine in the tensions, so both roots are closed-form.

Why centred and not the balanced pair: with ``T_s < T_m`` finger 2 is the
weaker finger, and for many widths no lateral offset equalizes the two forces
inside the closing branch (the object would be pushed towards finger 2 until
the fingers leave the model's range); :func:`balanced_force` reports where a
balance exists. Above
``T_high`` the slider sits on its end stop, the belt stops and the hand is a
plain gripper (mode c). The band is ``[T_low, min(T_high, T_max)]``; the
travel is the slider (= belt) advance reached by ``T_max``.

Defaults ``mu_b = 1.0`` (belt-object) and ``mu_f = 0.5`` (finger-object) are
the trial protocol's (docs/simulation.md).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .. import compiled, kinematics
from ..design import DesignBatch, GripperDesign
from ..errors import CrawlergripError
from ._model import PairedBatch, as_paired, has_capstan  # noqa: F401 (type of balanced_force's design)
from .grasp import _parallel_forces, finger_parallel_force, theta_M_for_face
from .parallel import _tension_of, parallel_posture
from .widths import METRIC_WIDTHS

__all__ = ["CrawlerBand", "crawler_band", "balanced_force"]


def _pair(db: PairedBatch, w, T_m, T_s, d, s):
    th1, ok1 = theta_M_for_face(db, w / 2 + d)
    th2, ok2 = theta_M_for_face(db, w / 2 - d)
    q = parallel_posture(db, th1, th2)
    f1 = finger_parallel_force(db, q, 1, T_m, T_s, s)["force"]
    f2 = finger_parallel_force(db, q, 2, T_m, T_s, s)["force"]
    return f1, f2, ok1 & ok2


def _newton2(fun, x0, y0, scale_x, scale_y, iters=40, tol=1e-10):
    """Vectorized 2-D Newton with forward differences; returns (x, y, residual, ok)."""
    x, y = x0.copy(), y0.copy()
    for _ in range(iters):
        r1, r2 = fun(x, y)
        hx, hy = 1e-7 * scale_x, 1e-7 * scale_y
        a1, a2 = fun(x + hx, y)
        b1, b2 = fun(x, y + hy)
        J11, J21 = (a1 - r1) / hx, (a2 - r2) / hx
        J12, J22 = (b1 - r1) / hy, (b2 - r2) / hy
        det = J11 * J22 - J12 * J21
        with np.errstate(divide="ignore", invalid="ignore"):
            dx = (-r1 * J22 + J12 * r2) / det
            dy = (-J11 * r2 + J21 * r1) / det
        dx = np.clip(np.nan_to_num(dx), -0.2 * scale_x, 0.2 * scale_x)
        dy = np.clip(np.nan_to_num(dy), -0.2 * scale_y, 0.2 * scale_y)
        x, y = x + dx, y + dy
        if np.all(np.maximum(np.abs(r1), np.abs(r2)) < tol):
            break
    r1, r2 = fun(x, y)
    res = np.maximum(np.abs(r1), np.abs(r2))
    return x, y, res, np.isfinite(res) & (res < 1e-7)


def balanced_force(design: GripperDesign | DesignBatch | PairedBatch, width, T_m, T_s, s=None):
    """Balanced-pair pinch force at given motor- and slider-side tensions (Newton on the offset).

    Parameters
    ----------
    design : GripperDesign, DesignBatch or PairedBatch
    width : array_like, shape (N,) + S' (or S for one design)
        Object width, m.
    T_m, T_s : array_like
        Tensions, N.
    s : array_like, optional
        Contact distance from the IP, m (the force does not depend on it).

    Returns
    -------
    (F, offset, ok)
        Force N, lateral offset m, bool (a balanced posture was found).
    """
    db, _ = as_paired(design)
    w = np.asarray(width, dtype=float)
    s = 0.0 if s is None else s
    T_m = np.broadcast_to(np.asarray(T_m, dtype=float), w.shape)
    T_s = np.broadcast_to(np.asarray(T_s, dtype=float), w.shape)

    def fun(d, _unused):
        f1, f2, _ = _pair(db, w, T_m, T_s, d, s)
        return f1 - f2, 0.0 * d

    d = np.zeros(w.shape)
    for _ in range(30):
        r = fun(d, None)[0]
        h = 1e-8
        dr = (fun(d + h, None)[0] - r) / h
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.clip(np.nan_to_num(-r / dr), -0.01, 0.01)
        d = d + step
        if np.all(np.abs(r) < 1e-10):
            break
    f1, f2, ok = _pair(db, w, T_m, T_s, d, s)
    ok = ok & np.isfinite(f1) & (np.abs(f1 - f2) < 1e-7 * np.maximum(1.0, np.abs(f1)))
    return 0.5 * (f1 + f2), d, ok


@dataclass
class CrawlerBand:
    """Draw-in band per design and width; arrays ``(W,)`` (one design) or ``(N, W)``, SI.

    Attributes
    ----------
    widths : numpy.ndarray
        Object widths, m.
    T_low, T_high : numpy.ndarray
        Tensions at which drawing in starts and at which the slider reaches its end, N
        (``T_high`` not capped; inf where no root exists below ``10*T_max``).
    travel : numpy.ndarray
        Belt advance reached by ``T_max``, m (0 if ``T_low >= T_max``).
    force_low, force_high : numpy.ndarray
        Pinch force at the two band edges, N.
    contact_tension : numpy.ndarray
        Tension at which free closing (stopper holding) brings the faces to the width, N;
        inf where the width cannot be pinched in parallel (wider than the rest aperture, or
        narrower than the parallel aperture at ``theta_M_max``, outside the MP range).
    transmittable : numpy.ndarray of bool
        ``mu_f*F + W <= mu_b*F`` at ``T_low``: the belt can carry the force.
    band_low, band_high, band_width : numpy.ndarray
        Worst over the graspable widths (narrower than the rest aperture): ``max T_low``,
        ``min(min T_high, T_max)``, ``max(0, high - low)``; shape ``()`` or (N,).
    travel_min : numpy.ndarray
        Smallest travel over the graspable widths, m.
    mu_b, mu_f, weight : float
        Belt-object and finger-object friction coefficients, and the object's weight (N).
    converged : numpy.ndarray of bool
        Every root met its tolerance and found a balanced pair.
    """

    widths: np.ndarray
    T_low: np.ndarray
    T_high: np.ndarray
    travel: np.ndarray
    force_low: np.ndarray
    force_high: np.ndarray
    contact_tension: np.ndarray
    transmittable: np.ndarray
    band_low: np.ndarray
    band_high: np.ndarray
    band_width: np.ndarray
    travel_min: np.ndarray
    mu_b: float
    mu_f: float
    weight: float
    converged: np.ndarray

    def to_dict(self) -> dict:
        """Fields as a dict."""
        return asdict(self)


def crawler_band(
    design: GripperDesign | DesignBatch,
    widths=METRIC_WIDTHS,
    mu_b: float = 1.0,
    mu_f: float = 0.5,
    weight: float = 0.0,
    *,
    direction: str | None = None,
    mu_t=None,
    F_sl=None,
    tau_f=None,
) -> CrawlerBand:
    """Tension band in which the crawler draws a pinched object in, per width.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s).
    widths : sequence of float
        Object widths, m (default the paper's object set, :data:`METRIC_WIDTHS`).
    mu_b, mu_f : float
        Belt-object and finger-object friction coefficients (>= 0).
    weight : float
        Force along the DP opposing the draw-in (the object's weight when lifted), N.
    direction, mu_t, F_sl, tau_f : optional
        Transmission friction (see :func:`~tendon_model.statics.parallel_grasp`): the
        belt force becomes ``a_m*T_m - a_s*T_s`` with the belt factors at the centred
        posture, and the slider moves above ``T_pt + F_sl`` (closing).

    Returns
    -------
    CrawlerBand
    """
    if mu_b < 0 or mu_f < 0 or weight < 0:
        raise CrawlergripError("mu_b, mu_f and weight must be >= 0")
    db, single = as_paired(design, direction, mu_t, F_sl, tau_f)
    w = np.asarray(widths, dtype=float).reshape(-1)
    if np.any(w <= 0):
        raise CrawlergripError("widths must be > 0 m")
    N = len(db)
    W = np.broadcast_to(w, (N, len(w)))
    col = lambda n: db.column(n, 2)  # noqa: E731
    T_pt, k_s, x_max, T_max = col("T_pt"), col("k_s"), col("x_max"), col("T_max")
    # Centred posture: both forces are affine in the tensions there,
    # f1 = a1*T_m + c1 and f2 = a2*T_m + b2*T_s + c2; read the coefficients off the model.
    # (The numbers of _pair(db, W, T_m, T_s, 0.0, 0.0) for the three tension pairs, sharing
    # the posture, springs and levers.)
    with np.errstate(invalid="ignore"):
        th_w, ok = theta_M_for_face(db, W / 2)
        (r0, _r0), (rm, _rm), (_, _rs) = _parallel_forces(
            db, parallel_posture(db, th_w, th_w), 0.0, [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)]
        )
        f1_0, f2_0, f1_m, f2_m, f2_s = r0["force"], _r0["force"], rm["force"], _rm["force"], _rs["force"]
        a1, c1 = f1_m - f1_0, f1_0
        a2, b2, c2 = f2_m - f2_0, f2_s - f2_0, f2_0
    # Widths the hand cannot grasp (wider than the rest aperture, or needing theta_M beyond
    # theta_M_max: `ok` from theta_M_for_face) are excluded.
    ok &= W < kinematics.aperture_parallel(db, np.zeros(W.shape))
    a1, c1, a2, b2, c2 = (np.where(ok, v, 0.0) for v in (a1, c1, a2, b2, c2))
    # Belt force a_m*T_m - a_s*T_s (1 and 1 without capstan friction), at the centred posture.
    if has_capstan(db):
        th_c, _ = theta_M_for_face(db, W / 2)
        bf = compiled.belt_factors(db, parallel_posture(db, th_c), db.sigma)
        a_m, a_s = bf[..., 0], bf[..., 1]
    else:
        a_m, a_s = 1.0, 1.0
    den = a_m - mu_f * a1

    def edge(T_s):
        with np.errstate(divide="ignore", invalid="ignore"):
            T = np.where(den > 0, (a_s * T_s + weight + mu_f * c1) / den, np.inf)
        T = np.where(ok & np.isfinite(T) & (T >= 0), T, np.inf)
        Tf = np.where(np.isfinite(T), T, 0.0)
        return T, a1 * Tf + c1, a2 * Tf + b2 * T_s + c2

    T_lo, F_lo, F2_lo = edge(T_pt)
    T_hi, F_hi, _ = edge(T_pt + k_s * x_max)
    T_c, _, _, _ = _tension_of(db, th_w)
    T_c = np.where(ok, T_c, np.inf)
    T_lo = np.maximum(T_lo, T_c)
    T_lo_f = np.where(np.isfinite(T_lo), T_lo, 0.0)
    F_lo, F2_lo = a1 * T_lo_f + c1, a2 * T_lo_f + b2 * T_pt + c2
    trans = np.isfinite(T_lo) & (mu_f * F_lo + weight <= mu_b * F2_lo)
    T_lo = np.where(trans, T_lo, np.inf)
    # Travel by T_max: T_max - T_pt - k_s*x = mu_f*f1(T_max) + W.
    x = (a_m * T_max - a_s * T_pt - mu_f * (a1 * T_max + c1) - weight) / (a_s * k_s)
    travel = np.where(np.isfinite(T_lo) & (T_lo < T_max), np.clip(x, 0.0, x_max), 0.0)
    conv = np.isfinite(a1) & np.isfinite(c1) & np.isfinite(b2)
    # Worst over the widths the hand can grasp at all (wider ones are excluded).
    band_low = np.where(ok.any(axis=1), np.where(ok, T_lo, -np.inf).max(axis=1), np.inf)
    band_high = np.minimum(np.where(ok, T_hi, np.inf).min(axis=1), T_max[:, 0])
    band_width = np.maximum(0.0, np.where(np.isfinite(band_low), band_high - band_low, 0.0))
    F_lo = np.where(np.isfinite(T_lo), F_lo, 0.0)
    F_hi = np.where(np.isfinite(T_hi), F_hi, 0.0)
    out = CrawlerBand(
        w,
        T_lo,
        T_hi,
        travel,
        F_lo,
        F_hi,
        np.broadcast_to(T_c, W.shape).copy(),
        trans,
        band_low,
        band_high,
        band_width,
        np.where(ok, travel, np.inf).min(axis=1),
        mu_b,
        mu_f,
        weight,
        conv.all(axis=1),
    )
    if single:
        out = CrawlerBand(
            **{
                k: (v[0] if isinstance(v, np.ndarray) and k != "widths" else v)
                for k, v in asdict(out).items()
            }
        )
    return out
