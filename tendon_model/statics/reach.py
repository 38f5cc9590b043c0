"""Draw-in reach: how far a flat box must be drawn up to touch a PP or the palm, against the crawler's travel.

Setting: a box of width ``w`` and thickness ``h`` lies flat on the ground,
pinched in the centred parallel posture (both DPs vertical on their stoppers,
their inner faces at ``x = +-w/2``), with the lower fingertip ``clearance``
above the ground, as the trial protocol holds it. The links and the palm are
capsules (the segment from joint to joint, radius ``link_thickness/2``), as in
the planar simulator. The box can rise between the DP faces until its top
face meets a PP or the palm: ``rise_needed`` is that height gain, the draw-in
a power grasp needs if the box is drawn up without turning.

The crawler can give at most its travel by ``T_max``,
:func:`~tendon_model.statics.crawler_band`'s ``travel`` with the box's weight
opposing the draw-in. ``reachable`` is ``travel >= rise_needed`` with the belt
able to carry the force and the fingers' forces balanced laterally when the
draw-in starts: a necessary condition for the power grasp by draw-in alone.
A box that is also turned (the paper's clockwise roll) can touch a PP
earlier; see ``docs/statics.md``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .. import kinematics
from ..design import DesignBatch, GripperDesign
from ..errors import CrawlergripError
from ._model import as_paired
from .crawler import balanced_force, crawler_band
from .grasp import theta_M_for_face
from .parallel import parallel_posture

__all__ = ["PAPER_BOXES", "BoxReach", "box_reach"]

#: The paper's four boxes as (width, thickness), m.
PAPER_BOXES: tuple[tuple[float, float], ...] = ((0.05, 0.01), (0.05, 0.03), (0.15, 0.01), (0.15, 0.03))

#: Samples along each capsule's segment (the lowest point is exact at the strip edges and
#: within about segment length / samples elsewhere: 0.05 mm for a 100 mm link).
_SAMPLES = 2001

_PARTS = ("PP1", "PP2", "palm")


@dataclass(frozen=True)
class BoxReach:
    """Draw-in reach per design and box; arrays ``(B,)`` (one design) or ``(N, B)``, SI.

    Attributes
    ----------
    widths, thicknesses : numpy.ndarray, shape (B,)
        The boxes, m.
    rise_needed : numpy.ndarray
        Height gain that brings the flat box's top face to a PP or the palm, m
        (0 where the box is already that tall; nan where the hand cannot pinch that
        width in parallel: wider than the rest aperture, or narrower than the MP range
        ``theta_M <= theta_M_max`` allows).
    touches : numpy.ndarray of str
        Which part it meets first: ``"PP1"``, ``"PP2"`` or ``"palm"`` ("" where nan).
    travel : numpy.ndarray
        The crawler's travel by ``T_max`` against the box's weight, m
        (:func:`~tendon_model.statics.crawler_band`).
    transmittable : numpy.ndarray of bool
        The belt can carry the draw-in force without slipping.
    balanced : numpy.ndarray of bool
        When the draw-in starts (``T_low``, ``T_s = T_pt``) some lateral offset of the box
        balances the two fingers' forces (:func:`~tendon_model.statics.balanced_force`). Where
        none does, the stronger finger 1 pushes the box sideways towards finger 2 instead.
    reachable : numpy.ndarray of bool
        ``transmittable and balanced and travel >= rise_needed``.
    palm_height : numpy.ndarray
        Height of the MP joints above the ground in that posture, m.
    clearance, density, depth, mu_b, mu_f : float
        Tip clearance (m), box density (kg/m^3) and depth (m), friction coefficients.
    """

    widths: np.ndarray
    thicknesses: np.ndarray
    rise_needed: np.ndarray
    touches: np.ndarray
    travel: np.ndarray
    transmittable: np.ndarray
    balanced: np.ndarray
    reachable: np.ndarray
    palm_height: np.ndarray
    clearance: float
    density: float
    depth: float
    mu_b: float
    mu_f: float

    def to_dict(self) -> dict:
        """Fields as a dict."""
        return asdict(self)


def _lowest_in_strip(a: np.ndarray, b: np.ndarray, radius: float, x_lo: float, x_hi: float) -> float:
    """Lowest point (y, m) of the capsule ``a``-``b`` of ``radius`` inside the strip ``x_lo <= x <= x_hi``.

    ``inf`` if the capsule does not reach into the strip.
    """
    s = np.linspace(0.0, 1.0, _SAMPLES)
    dx_ab = b[0] - a[0]
    if abs(dx_ab) > 0:  # the kinks of the lower envelope: segment points over the strip edges
        kinks = [(e - a[0]) / dx_ab for e in (x_lo - radius, x_lo, x_hi, x_hi + radius)]
        s = np.concatenate([s, [k for k in kinks if 0.0 <= k <= 1.0]])
    px = a[0] + s * dx_ab
    py = a[1] + s * (b[1] - a[1])
    d = np.maximum(np.maximum(x_lo - px, px - x_hi), 0.0)  # distance of the centre outside the strip
    inside = d <= radius
    if not inside.any():
        return float("inf")
    return float(np.min(py[inside] - np.sqrt(radius**2 - d[inside] ** 2)))


def box_reach(
    design: GripperDesign | DesignBatch,
    boxes=PAPER_BOXES,
    clearance: float = 1e-3,
    density: float = 500.0,
    depth: float = 0.1,
    mu_b: float = 1.0,
    mu_f: float = 0.5,
    gravity: float = 9.81,
) -> BoxReach:
    """How far each flat box must be drawn up to touch a PP or the palm, and can the crawler do it.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s); a batch is evaluated design by design.
    boxes : sequence of (width, thickness)
        Boxes lying flat, m (default the paper's four, :data:`PAPER_BOXES`).
    clearance : float
        Height of the lower fingertip above the ground, m (the trial protocol's 1 mm).
    density, depth : float
        Box density (kg/m^3) and out-of-plane depth (m): the weight the draw-in lifts.
    mu_b, mu_f : float
        Belt-object and finger-object friction coefficients.
    gravity : float
        m/s^2.

    Returns
    -------
    BoxReach
    """
    box_arr = np.asarray(boxes, dtype=float)
    if box_arr.ndim != 2 or box_arr.shape[1] != 2 or len(box_arr) == 0:
        raise CrawlergripError("boxes must be a sequence of (width, thickness) pairs, m")
    if not np.all(np.isfinite(box_arr)) or np.any(box_arr <= 0):
        raise CrawlergripError("box widths and thicknesses must be finite and > 0 m")
    for name, v in (
        ("clearance", clearance),
        ("density", density),
        ("depth", depth),
        ("mu_b", mu_b),
        ("mu_f", mu_f),
        ("gravity", gravity),
    ):
        if not np.isfinite(v) or v < 0:
            raise CrawlergripError(f"{name} must be finite and >= 0, got {v!r}")
    designs = [design] if isinstance(design, GripperDesign) else list(design)
    if not designs or not isinstance(designs[0], GripperDesign):
        raise CrawlergripError(
            f"design must be a GripperDesign or a DesignBatch, got {type(design).__name__}"
        )

    widths, thick = box_arr[:, 0], box_arr[:, 1]
    shape = (len(designs), len(box_arr))
    rise = np.full(shape, np.nan)
    touches = np.full(shape, "", dtype=object)
    travel = np.zeros(shape)
    trans = np.zeros(shape, dtype=bool)
    balanced = np.zeros(shape, dtype=bool)
    y_palm = np.full(shape, np.nan)
    for i, d in enumerate(designs):
        db, _ = as_paired(d)
        th, ok = theta_M_for_face(db, widths[None, :] / 2)
        q = parallel_posture(db, th)[0]
        yp = kinematics.palm_height_for_tip_clearance(d, q, clearance)
        fp = kinematics.finger_points(d, q, yp)
        r = d.link_thickness / 2
        for j, (w, h) in enumerate(box_arr):
            weight = density * w * h * depth * gravity
            band = crawler_band(d, widths=[w], mu_b=mu_b, mu_f=mu_f, weight=weight)
            travel[i, j] = float(band.travel[0])
            trans[i, j] = bool(band.transmittable[0])
            T_low = float(band.T_low[0])
            if np.isfinite(T_low):
                balanced[i, j] = bool(balanced_force(d, np.array([w]), T_low, d.T_pt)[2][0])
            if not ok[0, j]:
                continue
            y_palm[i, j] = yp[j]
            caps = {
                "PP1": (fp.mp1[j], fp.ip1[j]),
                "PP2": (fp.mp2[j], fp.ip2[j]),
                "palm": (np.array([-d.l_M / 2, yp[j]]), np.array([d.l_M / 2, yp[j]])),
            }
            lows = {k: _lowest_in_strip(a, b, r, -w / 2, w / 2) for k, (a, b) in caps.items()}
            part = min(_PARTS, key=lambda k: lows[k])
            rise[i, j] = max(lows[part] - h, 0.0)
            touches[i, j] = part
    with np.errstate(invalid="ignore"):
        reach = trans & balanced & (travel >= rise)
    out = [rise, touches.astype(str), travel, trans, balanced, reach, y_palm]
    if isinstance(design, GripperDesign):
        out = [v[0] for v in out]
    return BoxReach(widths, thick, *out, clearance, density, depth, mu_b, mu_f)
