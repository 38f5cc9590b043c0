"""The thin-object limit: the thinnest plate a design can lift off a flat surface (quasi-static).

The hand closes in parallel with its fingertips ``c`` (the tip clearance)
above the ground. A fingertip is a circle of radius ``r`` (``tip_radius``)
whose centre is then ``c + r`` above the ground. A plate of thickness ``t``
lying flat, ``c < t < c + r``, meets each tip at its top end corner; the
contact normal (corner to tip centre) leans ``phi`` above the horizontal, with

    sin(phi) = (c + r - t) / r.

Each tip pushes on the corner along the normal (downwards by ``N sin(phi)``)
and its friction along the circle's tangent can push up by at most
``mu N cos(phi)``. Both tips press with the same horizontal force ``H`` (the
parallel grasp force at the plate's width: the plate's horizontal balance), so
the normal force of tip ``i`` is ``N_i = H / (cos(phi) + mu_i sin(phi))`` at the
friction limit and its largest upward force is

    V_i = N_i (mu_i cos(phi) - sin(phi)) = H tan(lambda_i - phi),

``lambda_i = atan(mu_i)`` its friction angle. The plate is free to turn: its
moment balance about its centre (the two corners at ``-+L/2``, the horizontal
forces at the same height and opposite) asks for equal vertical forces, so
once the ground lets go each tip carries half the weight. The plate leaves
the ground held when both can:

    H tan(lambda_min - phi) >= m g / 2,    lambda_min = atan(min(mu_f, mu_b)),

``mu_f`` the finger-plate friction (finger 1), ``mu_b`` the belt-plate friction
(finger 2's crawler). (Without the moment balance, a rigid wedge that cannot
turn, the condition would be the sum ``H [tan(lambda_f - phi) + tan(lambda_b - phi)] >= m g``;
the simulated plates show the difference: they start to rise and then slip at the
weaker tip and tip out, docs/statics.md.) The left side grows with ``t``
(``phi`` falls) and the weight ``m = density * L * t * depth`` slowly, so the
thinnest liftable plate is the root in ``(c, c + r]``. At or below ``c`` the tips
pass over the plate; from ``c + r`` on the contact is on the flat inner faces
(``phi = 0``). For a light plate (``m g << H``) the limit is ``phi* = lambda_min``,
whatever the grasp force: with the default frictions (fingers 0.5)
``t* = c + r (1 - sin(atan 0.5)) = c + 0.553 r`` = 5.4 mm for the 8 mm tip.
The tips must arrive parallel: where the parallel-link stopper releases on the
free-closing path (:func:`~tendon_model.statics.parallel_path`) while the hand is
still wider than the plate, the DPs curl in before they touch it and the limit
is inf. Derivation, assumptions and what the simulation adds: ``docs/statics.md``, "The thin-object limit".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import CrawlergripError
from ..materials import Material, material

__all__ = ["ThinPlateLimit", "thin_plate_limit", "wedge_capacity", "TIP_CLEARANCE", "PLATE_LENGTH"]

#: The trial protocol's default tip clearance, m (planar_sim.TrialProtocol.tip_clearance).
TIP_CLEARANCE: float = 1e-3
#: Default plate length (its width in the hand), m: the paper's widest box.
PLATE_LENGTH: float = 0.150
_G = 9.81


@dataclass(frozen=True)
class ThinPlateLimit:
    """The thin-object limit of each design (SI), arrays of shape (N,).

    Attributes
    ----------
    thickness : numpy.ndarray
        Thinnest liftable plate, m (inf: none, e.g. the plate is wider than the
        open hand or too heavy for the grasp force).
    phi : numpy.ndarray
        Contact angle above the horizontal at that thickness, rad.
    grasp_force : numpy.ndarray
        Horizontal squeeze ``H``: the parallel grasp force at the plate's length
        with the contact at the tip, at ``T_max``, N (0 where the width is not graspable
        or the DPs do not arrive parallel).
    mu_finger, mu_belt : float
        Frictions used.
    material : str
        The plate's material.
    parallel : numpy.ndarray of bool
        The DPs reach the plate's width still parallel on the free-closing path
        (False: the stopper releases first, the tips arrive curled, ``thickness`` is inf).
    """

    thickness: np.ndarray
    phi: np.ndarray
    grasp_force: np.ndarray
    mu_finger: float
    mu_belt: float
    material: str
    parallel: np.ndarray


def wedge_capacity(
    t: np.ndarray | float,
    tip_radius: np.ndarray | float,
    tip_clearance: float,
    mu_finger: float,
    mu_belt: float,
) -> np.ndarray:
    """Largest upward force per newton of horizontal squeeze that each tip can put on a plate's corner.

    ``tan(lambda_min - phi)`` (dimensionless), ``lambda_min = atan(min(mu_finger, mu_belt))``,
    with ``sin(phi) = (c + r - t) / r`` clipped to ``[0, 1]``: negative where the
    weaker tip cannot hold its end of the plate whatever its weight. The plate
    is held off the ground when this times the squeeze ``H`` is at least half
    its weight (module notes).

    Parameters
    ----------
    t : float or array_like
        Plate thickness, m.
    tip_radius : float or array_like
        Fingertip radius ``r``, m.
    tip_clearance : float
        Height ``c`` of the tips above the ground, m.
    mu_finger, mu_belt : float
        Finger-plate and belt-plate friction coefficients.

    Returns
    -------
    numpy.ndarray
    """
    r = np.asarray(tip_radius, dtype=float)
    s = np.clip((tip_clearance + r - np.asarray(t, dtype=float)) / r, 0.0, 1.0)
    phi = np.arcsin(s)
    with np.errstate(over="ignore", invalid="ignore"):
        return np.tan(math.atan(min(mu_finger, mu_belt)) - phi)


def thin_plate_limit(
    designs,
    plate: str | Material = "default",
    length: float = PLATE_LENGTH,
    depth: float = 0.100,
    tip_clearance: float = TIP_CLEARANCE,
    mu_finger: float | None = None,
    mu_belt: float | None = None,
    grasp_force: np.ndarray | float | None = None,
) -> ThinPlateLimit:
    """The thinnest plate of a material each design can lift off a flat surface (see the module notes).

    Parameters
    ----------
    designs : GripperDesign or DesignBatch
        The design(s): ``tip_radius``, ``T_max`` and the hand's parallel grasp force.
    plate : str or Material
        The plate's material (:data:`tendon_model.materials.MATERIALS`): its
        density and its frictions against the fingers and the belt.
    length : float
        The plate's length across the hand (the grasp width), m.
    depth : float
        Its out-of-plane depth, m (the paper's objects: 0.1).
    tip_clearance : float
        Height of the fingertips above the ground while they close, m (the trial protocol's 1 mm).
    mu_finger, mu_belt : float, optional
        Override the material's finger and belt frictions.
    grasp_force : float or array_like, optional
        Override the horizontal squeeze ``H``, N (default: :func:`~tendon_model.statics.parallel_grasp`
        at ``length`` and ``T_max`` with the contact at the tip, ``s = l_D - tip_radius``).

    Returns
    -------
    ThinPlateLimit

    Raises
    ------
    CrawlergripError
        A length, depth or clearance that is not a finite number > 0 (clearance >= 0).
    """
    from ._model import as_paired

    for name, v, low in (("length", length, 0.0), ("depth", depth, 0.0)):
        if not (math.isfinite(v) and v > low):
            raise CrawlergripError(f"{name}={v!r} must be a finite number > 0 m")
    if not (math.isfinite(tip_clearance) and tip_clearance >= 0):
        raise CrawlergripError(f"tip_clearance={tip_clearance!r} must be a finite number >= 0 m")
    m = material(plate)
    mu_f = m.mu_finger if mu_finger is None else float(mu_finger)
    mu_b = m.mu_belt if mu_belt is None else float(mu_belt)
    db, _ = as_paired(designs, None, None, None, None)
    r = np.asarray(db.tip_radius, dtype=float).reshape(-1)
    if grasp_force is None:
        from .grasp import _parallel_grasp_paired

        n = len(db)
        W = np.full((n, 1), length)
        T = db.T_max.reshape(n, 1)
        s = (db.l_D - db.tip_radius).reshape(n, 1)
        pg = _parallel_grasp_paired(db, W, T, "free", s)
        H = np.where(pg.feasible[:, 0] & np.isfinite(pg.force[:, 0]), pg.force[:, 0], 0.0)
    else:
        H = np.broadcast_to(np.asarray(grasp_force, dtype=float), r.shape).copy()
    from .. import kinematics
    from .parallel import parallel_path

    # The tips must reach the plate in parallel: if the stopper releases on the free-closing path
    # while the hand is still wider than the plate, the DPs arrive curled and there is no pinch.
    path = parallel_path(db, n=65)
    gap_at_release = kinematics.aperture_parallel(db, np.asarray(path.ip_flexion_onset_theta_M, dtype=float))
    parallel = ~((np.asarray(path.end_state) == "ip_flexion") & (gap_at_release > length))
    H = np.where(parallel, H, 0.0)
    w_per_t = m.density * length * depth * _G / 2  # half the weight per metre of thickness, N/m

    def excess(t: np.ndarray) -> np.ndarray:
        return H * wedge_capacity(t, r, tip_clearance, mu_f, mu_b) - w_per_t * t

    lo = np.full_like(r, tip_clearance)
    hi = tip_clearance + r
    ok = (H > 0) & (excess(hi) >= 0)
    for _ in range(80):  # bisection: excess(lo) < 0 <= excess(hi)
        mid = 0.5 * (lo + hi)
        up = excess(mid) >= 0
        hi = np.where(up, mid, hi)
        lo = np.where(up, lo, mid)
    t = np.where(ok, hi, np.inf)
    phi = np.where(ok, np.arcsin(np.clip((tip_clearance + r - hi) / r, 0.0, 1.0)), np.nan)
    return ThinPlateLimit(t, phi, H, mu_f, mu_b, m.name, parallel)
