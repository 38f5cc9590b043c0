"""Precision-grasp band: the motor tensions at which a parallel pinch holds with the slider at rest.

The paper's discussion asks for a slider spring "moderately strong to enable
both of the precision-grasp and power-grasp in the motor torque range". The
precision grasp is mode (a): both DPs on their stoppers pinch the object in
parallel and the slider has not left its rest, so the belt, gripped by the
object, does not move and the object stays where it is in the hand. This module
gives, for an object of width ``w`` (m) between the DP inner faces, the interval
``[T_low, T_high]`` of motor tension over which that holds, and its length,
the **precision band** (N).

Setting (as :mod:`~tendon_model.statics.crawler`): the object centred, contacts
on the DP faces at ``s`` from the IP (default ``l_D/2``). At the centred
posture the joint balances are affine in the tensions (the posture depends on
the width only), so every edge below is the root of an affine function of ``T_m``:

* **contact** ``T_c``: free closing (belt unloaded, ``T_s = T_m``, stoppers
  holding) brings the faces to the width; below it the fingers do not touch;
* **force**: both pinch forces ``F1(T_m)``, ``F2(T_m)`` of the free-belt pinch
  are at least ``min_force`` (N; e.g. the weight over twice the friction);
* **stoppers**: both stopper reactions are >= 0 at the contact ``s`` (the DPs
  stay parallel; a negative reaction means the DP rotates off parallel);
* **slider at rest**: with the object gripping the belt, the belt's balance
  ``a_m*T_m - a_s*T_s = F_belt`` moves the slider once the motor side exceeds
  what holds the belt: the object, ``mu_f*F1 + W`` (it is drawn in: the
  crawler band's start, :func:`~tendon_model.statics.crawler_band`), or the
  belt's own grip ``mu_b*F2`` (it slips on the object), with ``T_s`` at the
  slider's rest tension ``T_pt`` (plus the slider's friction). Mode (a) ends
  at the smaller root;
* **motor**: ``T_m <= T_max``.

If free closing meets the object only after the unloaded slider has left its
rest (``T_c`` above the free a -> b switch, :func:`free_switch_tensions`),
the slider is already moving at contact and the band is empty. Before the
slider moves the belt end yields only through the stiff compliance ``K``
(``(T_pt - T_s)/K``, about 0.2 mm at the paper's ``K`` and ``T_pt``), the
model's "the object does not move".

``T_low`` is the largest lower edge, ``T_high`` the smallest upper edge; the
band is ``max(0, T_high - T_low)``, 0 where the width cannot be pinched in
parallel (wider than the rest aperture, or beyond the MP range). SI: m, N.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .. import compiled, kinematics
from ..design import DesignBatch, GripperDesign
from ..errors import ArgumentError
from ._model import as_paired, free_tension, has_capstan
from .grasp import _parallel_forces, theta_M_for_face
from .modes import free_switch_tensions
from .parallel import _tension_of, parallel_posture

__all__ = ["PrecisionBand", "precision_band", "LOW_LIMITS", "HIGH_LIMITS", "PRECISION_WIDTH"]

#: Default object width of the precision band, m: the paper's 20 mm cylinder.
PRECISION_WIDTH: float = 0.020
#: What sets ``T_low``: codes of :attr:`PrecisionBand.low_limit`.
LOW_LIMITS: tuple[str, ...] = ("contact", "force", "stopper", "none")
#: What sets ``T_high``: codes of :attr:`PrecisionBand.high_limit`.
HIGH_LIMITS: tuple[str, ...] = ("T_max", "drawn_in", "belt_slips", "stopper", "none")


@dataclass
class PrecisionBand:
    """Precision-grasp band of each design at one width; arrays shape ``()`` (one design) or (N,), SI.

    Attributes
    ----------
    width : float
        Object width between the DP inner faces, m.
    T_low, T_high : numpy.ndarray
        Motor tensions where the band starts and ends, N (NaN where the band is empty).
    band : numpy.ndarray
        ``max(0, T_high - T_low)``, N (0 where empty).
    contact_tension : numpy.ndarray
        Tension at which free closing reaches the width, N (inf where the width cannot be
        pinched in parallel).
    force_low, force_high : numpy.ndarray
        Finger 1's pinch force at ``T_low`` and ``T_high``, N (NaN where empty).
    low_limit, high_limit : numpy.ndarray of str
        What sets each edge (:data:`LOW_LIMITS`, :data:`HIGH_LIMITS`; ``"none"`` where empty).
    feasible : numpy.ndarray of bool
        The width can be pinched in parallel and the band is not empty.
    s : numpy.ndarray
        Contact distance from the IP along the DP, m.
    mu_b, mu_f, weight, min_force : float
        Belt-object and finger-object friction, the weight opposing the draw-in (N) and the
        smallest pinch force that counts as holding (N).
    """

    width: float
    T_low: np.ndarray
    T_high: np.ndarray
    band: np.ndarray
    contact_tension: np.ndarray
    force_low: np.ndarray
    force_high: np.ndarray
    low_limit: np.ndarray
    high_limit: np.ndarray
    feasible: np.ndarray
    s: np.ndarray
    mu_b: float
    mu_f: float
    weight: float
    min_force: float

    def to_dict(self) -> dict:
        """Fields as a dict."""
        return asdict(self)


def _edges(alpha: np.ndarray, beta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where ``alpha*T + beta >= 0``: (lower edge, upper edge) of T, N (-inf/inf where unbounded)."""
    root = -beta / alpha
    lo = np.where(
        alpha > 0, root, np.where((alpha == 0) & (beta >= 0), -np.inf, np.where(alpha == 0, np.inf, -np.inf))
    )
    hi = np.where(alpha < 0, root, np.where((alpha == 0) & (beta < 0), -np.inf, np.inf))
    return lo, hi


def precision_band(
    design: GripperDesign | DesignBatch,
    width: float = PRECISION_WIDTH,
    mu_b: float = 1.0,
    mu_f: float = 0.5,
    weight: float = 0.0,
    min_force: float = 0.0,
    s: float | np.ndarray | None = None,
) -> PrecisionBand:
    """The tension band of a parallel pinch of width ``width`` with the slider at rest (mode a).

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s); transmission friction (``mu_t``, ``F_sl``, ``tau_f``) is read from it
        (closing direction).
    width : float
        Object width between the DP inner faces, m (> 0); default the 20 mm cylinder.
    mu_b, mu_f : float
        Belt-object and finger-object friction coefficients (>= 0; the trial protocol's 1.0 and 0.5).
    weight : float
        Force along the DP opposing the draw-in (the object's weight when lifted), N (>= 0).
    min_force : float
        Smallest pinch force that counts as holding, N (>= 0).
    s : float or array_like, optional
        Contact distance from the IP along the DP, m; default ``l_D/2``.

    Returns
    -------
    PrecisionBand
    """
    for name, v in (("mu_b", mu_b), ("mu_f", mu_f), ("weight", weight), ("min_force", min_force)):
        if not (np.isfinite(v) and v >= 0):
            raise ArgumentError(name, v, f"{name} >= 0 (finite)")
    if not (np.isfinite(width) and width > 0):
        raise ArgumentError("width", width, "width > 0 m (finite)")
    with np.errstate(invalid="ignore", divide="ignore"):  # out-of-range widths give NaN, masked below
        return _precision_band(design, width, mu_b, mu_f, weight, min_force, s)


def _precision_band(design, width, mu_b, mu_f, weight, min_force, s) -> PrecisionBand:
    db, single = as_paired(design, "closing")
    N = len(db)
    col = lambda n: db.column(n, 0).reshape(N)  # noqa: E731
    W = np.full(N, float(width))
    s_arr = col("l_D") / 2 if s is None else np.broadcast_to(np.asarray(s, dtype=float), (N,)).astype(float)
    th, ok = theta_M_for_face(db, W / 2)
    q = parallel_posture(db, th, th)
    (r0, p0), (r1, p1), (_, ps) = _parallel_forces(db, q, s_arr, [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)])
    ok = ok & (W < kinematics.aperture_parallel(db, np.zeros(N)))
    # Finger 1 needs only T_m, finger 2 only T_s (and T_m through capstan friction):
    # g1 = a1*T_m + c1, g2 = a2*T_m + b2*T_s + c2 for the force and the stopper reaction.
    coef = {}
    for key in ("force", "lambda_s"):
        coef[key] = (
            r1[key] - r0[key],
            r0[key],
            p1[key] - p0[key],
            ps[key] - p0[key],
            p0[key],
        )
    ratio = free_tension(db, q, 1.0) if has_capstan(db) else np.ones(N)  # free belt: T_s = ratio*T_m
    T_pt = col("T_pt")  # with the slider's friction (closing)
    if has_capstan(db):
        bf = compiled.belt_factors(db, q, db.sigma)
        a_m, a_s = bf[..., 0], bf[..., 1]
    else:
        a_m, a_s = np.ones(N), np.ones(N)
    T_max = col("T_max")
    # Lower and upper edges of the free-belt pinch conditions.
    lows, highs = [], []
    for key, shift, tag in (("force", -min_force, "force"), ("lambda_s", 0.0, "stopper")):
        a1, c1, a2, b2, c2 = coef[key]
        for alpha, beta in ((a1, c1 + shift), (a2 + b2 * ratio, c2 + shift)):
            lo, hi = _edges(alpha, beta)
            lows.append((lo, tag))
            highs.append((hi, tag))
    T_c, _, _, _ = _tension_of(db, th)
    T_c = np.where(ok & np.isfinite(T_c), T_c, np.inf)
    lows.append((T_c, "contact"))
    # Slider leaves its rest with the object gripping the belt (T_s = T_pt):
    # a_m*T - a_s*T_pt = mu_f*F1(T) + W (drawn in) or = mu_b*F2(T, T_pt) (belt slips).
    a1, c1, a2, b2, c2 = coef["force"]
    den = a_m - mu_f * a1
    T_draw = np.where(den > 0, (a_s * T_pt + weight + mu_f * c1) / den, np.inf)
    den2 = a_m - mu_b * a2
    T_slip = np.where(den2 > 0, (a_s * T_pt + mu_b * (b2 * T_pt + c2)) / den2, np.inf)
    highs += [(T_max, "T_max"), (T_draw, "drawn_in"), (T_slip, "belt_slips")]
    lo_v = np.stack([v for v, _ in lows])
    hi_v = np.stack([v for v, _ in highs])
    i_lo, i_hi = np.argmax(lo_v, axis=0), np.argmin(hi_v, axis=0)
    T_low, T_high = lo_v[i_lo, np.arange(N)], hi_v[i_hi, np.arange(N)]
    # The slider must still be at rest when free closing reaches the object.
    Tb_free, _ = free_switch_tensions(db)
    feasible = ok & np.isfinite(T_low) & (T_high > T_low) & (T_c < np.asarray(Tb_free).reshape(N))
    band = np.where(feasible, T_high - T_low, 0.0)
    f1 = lambda T: coef["force"][0] * T + coef["force"][1]  # noqa: E731
    nan = np.full(N, np.nan)
    out = PrecisionBand(
        width=float(width),
        T_low=np.where(feasible, T_low, nan),
        T_high=np.where(feasible, T_high, nan),
        band=band,
        contact_tension=T_c,
        force_low=np.where(feasible, f1(np.where(feasible, T_low, 0.0)), nan),
        force_high=np.where(feasible, f1(np.where(feasible, T_high, 0.0)), nan),
        low_limit=np.where(feasible, np.array([lows[i][1] for i in i_lo]), "none"),
        high_limit=np.where(feasible, np.array([highs[i][1] for i in i_hi]), "none"),
        feasible=feasible,
        s=s_arr,
        mu_b=float(mu_b),
        mu_f=float(mu_f),
        weight=float(weight),
        min_force=float(min_force),
    )
    if single:
        for k in (
            "T_low",
            "T_high",
            "band",
            "contact_tension",
            "force_low",
            "force_high",
            "low_limit",
            "high_limit",
            "feasible",
            "s",
        ):
            setattr(out, k, getattr(out, k)[0])
    return out
