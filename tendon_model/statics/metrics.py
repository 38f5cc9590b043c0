"""Quasi-static design metrics: one row of numbers per design.

:data:`METRICS` names every column :func:`design_metrics` returns, with its
SI unit and a one-line description; the screening and sensitivity code read
it to label tables and plots. The functions that compute the rows live in
:mod:`tendon_model.statics.grasp`, :mod:`~tendon_model.statics.closing`,
:mod:`~tendon_model.statics.modes`, :mod:`~tendon_model.statics.contacts` and
:mod:`~tendon_model.statics.crawler`; this module only assembles them.

Unless a description says otherwise a metric is evaluated at the design's
``T_max`` with a free crawler (``T_s = T_m``), and over the grasp widths of
the paper's object set, :data:`METRIC_WIDTHS`. Postures that need a joint
outside its range (``0 <= theta_M <= theta_M_max``, ``theta_I <=
theta_I_max``) count as not graspable, as widths wider than the rest
aperture do; nothing is extrapolated past a range stop.
"""

from __future__ import annotations

import numpy as np

from ..errors import CrawlergripError, UnknownKeyError
from .widths import METRIC_WIDTHS

__all__ = [
    "METRICS",
    "OPTIONAL_METRICS",
    "METRIC_WIDTHS",
    "STOPPER_CONTACT_FRACTION",
    "DesignMetrics",
    "design_metrics",
]

#: Where on the DP (fraction of ``l_D`` from the IP joint) ``stopper_holds_all`` puts the contact.
STOPPER_CONTACT_FRACTION: float = 0.5

#: name -> (SI unit, description) of every column of :func:`design_metrics`.
METRICS: dict[str, tuple[str, str]] = {
    "grasp_force_min": (
        "N",
        "smallest parallel-grasp normal force over METRIC_WIDTHS at T_max, free crawler "
        "(0 where a width cannot be pinched in parallel: wider than aperture_rest, or narrower "
        "than the parallel aperture at theta_M_max, the end of the MP range)",
    ),
    "grasp_force_max": ("N", "largest parallel-grasp normal force over METRIC_WIDTHS at T_max"),
    "grasp_force_flatness": ("1", "grasp_force_min / grasp_force_max (1 = flat against object size)"),
    "stopper_holds_all": (
        "bool",
        "the parallel-link stopper holds (multiplier >= 0) at every width with the contact at "
        "STOPPER_CONTACT_FRACTION of the DP from the IP joint",
    ),
    "stopper_contact_min": (
        "1",
        "largest over widths of the lowest contact position (fraction of l_D from the IP joint) at "
        "which the stopper still holds; <= 0: holds anywhere, > 1: nowhere on the DP",
    ),
    "aperture_rest": ("m", "gap between the DP inner faces in the initial pose (T_m = 0)"),
    "aperture_margin": ("m", "aperture_rest - 150 mm (the widest object of the paper's set)"),
    "closing_onset_tension": ("N", "tension at which the MP joints leave their hard stop (free closing)"),
    "ip_flexion_onset_tension": (
        "N",
        "tension at which the stopper releases and the IP flexes during free closing "
        "(on the MP range stop if the MP reaches theta_M_max first); inf if the fingers meet first",
    ),
    "T_switch_b": ("N", "tension at which the slider starts to move (mode a -> b), unloaded crawler"),
    "T_switch_c": ("N", "tension at which the slider reaches its end (mode b -> c), unloaded crawler"),
    "switch_margin": ("N", "T_max - T_switch_c (> 0: mode c, full grasp force, is reached)"),
    "ejection_free_fraction": (
        "1",
        "fraction of the enveloping grasp-state map (PP + DP contacts, see grasp_state_map) "
        "in which both contact forces are non-negative at T_max, over its postures inside the "
        "joint ranges (0 if none is)",
    ),
    "draw_in_band_low": (
        "N",
        "tension from which the crawler draws a pinched object in, worst over the graspable widths "
        "(belt force T_m - T_s beats the friction mu_f*F on finger 1; see crawler_band); inf: never",
    ),
    "draw_in_band_high": (
        "N",
        "tension at which the slider reaches its end while drawing in (crawler stops), "
        "worst over the graspable widths; capped at T_max",
    ),
    "draw_in_band_width": ("N", "max(0, draw_in_band_high - draw_in_band_low)"),
    "draw_in_travel": (
        "m",
        "crawler travel reached by T_max while drawing in, worst over the graspable widths (<= x_max)",
    ),
    "converged": ("bool", "every solve behind this row met its residual tolerance"),
}

#: Columns :func:`design_metrics` adds on request (``plate=``), name -> (SI unit, description).
OPTIONAL_METRICS: dict[str, tuple[str, str]] = {
    "thin_plate_min": (
        "m",
        "thinnest plate of the requested material (150 mm long, 100 mm deep) the design lifts off a flat "
        "surface, quasi-static (tendon_model.statics.thin.thin_plate_limit: tip radius, tip clearance "
        "1 mm, finger and belt friction, grasp force); inf: none",
    ),
}


class DesignMetrics:
    """One row of :data:`METRICS` per design.

    Access a column as ``m["grasp_force_min"]`` (numpy array of length N, SI),
    iterate over names with ``m.keys()``, or convert with :meth:`to_dict` /
    :meth:`to_dataframe`. ``m.units`` maps each name to its unit.

    Attributes
    ----------
    columns : dict of str to numpy.ndarray
        The metrics, each shape (N,).
    widths : tuple of float
        Grasp widths the force metrics were evaluated at, m.
    T_m : numpy.ndarray
        Tension the force metrics used, N, shape (N,).
    """

    def __init__(self, columns: dict[str, np.ndarray], widths: tuple[float, ...], T_m: np.ndarray):
        self.columns = columns
        self.widths = tuple(widths)
        self.T_m = T_m

    @property
    def units(self) -> dict[str, str]:
        """Unit of each metric."""
        return {k: {**METRICS, **OPTIONAL_METRICS}[k][0] for k in self.columns}

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.columns[name]
        except KeyError:
            raise UnknownKeyError("metric", name, list(self.columns)) from None

    def __len__(self) -> int:
        return len(next(iter(self.columns.values())))

    def keys(self):
        """Metric names, in :data:`METRICS` order."""
        return self.columns.keys()

    def to_dict(self) -> dict[str, np.ndarray]:
        """The columns as a dict of arrays (copies)."""
        return {k: np.array(v) for k, v in self.columns.items()}

    def to_dataframe(self):
        """A :class:`pandas.DataFrame`, one row per design, columns named as in :data:`METRICS`."""
        import pandas as pd

        return pd.DataFrame(self.to_dict())

    def row(self, i: int) -> dict[str, float]:
        """Metrics of design ``i`` as plain Python numbers."""
        return {k: (bool(v[i]) if v.dtype == bool else float(v[i])) for k, v in self.columns.items()}

    def __repr__(self) -> str:
        return f"DesignMetrics(N={len(self)}, metrics={len(self.columns)})"


def design_metrics(
    designs,
    widths: tuple[float, ...] = METRIC_WIDTHS,
    chunk: int = 2048,
    mu_b: float = 1.0,
    mu_f: float = 0.5,
    *,
    direction: str | None = None,
    mu_t=None,
    F_sl=None,
    tau_f=None,
    plate: str | None = None,
) -> DesignMetrics:
    """Evaluate every metric of :data:`METRICS` for each design (vectorized, no simulation).

    Parameters
    ----------
    designs : GripperDesign or DesignBatch
        The design(s).
    widths : tuple of float
        Grasp widths, m (default the paper's object set, :data:`METRIC_WIDTHS`).
    chunk : int
        Designs per evaluation block (bounds memory; about 1 kB per design and width).
    mu_b, mu_f : float
        Belt-object and finger-object friction for the draw-in band.
    direction : {"closing", "releasing"}, optional
        Loading path of the transmission-friction terms (default closing).
    mu_t, F_sl, tau_f : float or array_like, optional
        Transmission-friction constants replacing the designs' (docs/model.md).
    plate : str, optional
        A material name (:data:`tendon_model.materials.MATERIALS`): add the column
        ``thin_plate_min`` (:data:`OPTIONAL_METRICS`), the thinnest plate of that
        material each design lifts off a flat surface. Off by default, so the
        default table (screening, sensitivity) keeps its columns.

    Returns
    -------
    DesignMetrics
        One row per design (one row for a single GripperDesign).
    """
    from .. import kinematics
    from ._model import as_paired
    from .contacts import ejection_free_fraction
    from .crawler import crawler_band
    from .grasp import _parallel_grasp_paired
    from .modes import free_switch_tensions
    from .parallel import parallel_path

    db, _ = as_paired(designs, direction, mu_t, F_sl, tau_f)
    w = np.asarray(widths, dtype=float).reshape(-1)
    if w.size == 0 or np.any(w <= 0):
        raise CrawlergripError("widths must be a non-empty sequence of widths > 0 m")
    parts: list[dict[str, np.ndarray]] = []
    for start in range(0, len(db), chunk):
        sub = db.take(np.arange(start, min(start + chunk, len(db))))
        n = len(sub)
        W = np.broadcast_to(w, (n, len(w)))
        T = np.broadcast_to(sub.T_max[:, None], W.shape)
        s_mid = STOPPER_CONTACT_FRACTION * sub.l_D[:, None]
        pg = _parallel_grasp_paired(sub, W, T, "free", np.broadcast_to(s_mid, W.shape))
        f = pg.force
        fmin, fmax = f.min(axis=1), f.max(axis=1)
        feas = pg.feasible
        s_rel = np.where(feas, np.maximum(pg.s_min1, pg.s_min2) / sub.l_D[:, None], -np.inf)
        rest = kinematics.aperture_parallel(sub, np.zeros(n))
        path = parallel_path(sub, n=65)
        Tb, Tc = free_switch_tensions(sub)
        ejection_free = ejection_free_fraction(sub)
        band = crawler_band(sub, tuple(w), mu_b=mu_b, mu_f=mu_f)
        conv = (
            pg.converged.all(axis=1) & band.converged & (path.residual < 1e-9)
            # The grasp-state map adds nothing: every state code is >= 0, so its term
            # all(isfinite(residual) | (state >= 0)) always held.
        )
        with np.errstate(invalid="ignore", divide="ignore"):
            flat = np.where(fmax > 0, fmin / fmax, 0.0)
        parts.append(
            {
                "grasp_force_min": fmin,
                "grasp_force_max": fmax,
                "grasp_force_flatness": flat,
                "stopper_holds_all": np.all(pg.stopper_holds | ~feas, axis=1) & feas.any(axis=1),
                "stopper_contact_min": np.where(feas.any(axis=1), s_rel.max(axis=1), np.inf),
                "aperture_rest": rest,
                "aperture_margin": rest - 0.150,
                "closing_onset_tension": path.closing_onset_tension,
                "ip_flexion_onset_tension": path.ip_flexion_onset_tension,
                "T_switch_b": Tb,
                "T_switch_c": Tc,
                "switch_margin": sub.T_max - Tc,
                "ejection_free_fraction": ejection_free,
                "draw_in_band_low": band.band_low,
                "draw_in_band_high": band.band_high,
                "draw_in_band_width": band.band_width,
                "draw_in_travel": np.where(np.isfinite(band.travel_min), band.travel_min, 0.0),
                "converged": conv,
            }
        )
    cols = {k: np.concatenate([p[k] for p in parts]) for k in METRICS}
    if plate is not None:
        from .thin import thin_plate_limit

        cols["thin_plate_min"] = thin_plate_limit(db, plate).thickness
    return DesignMetrics(cols, tuple(w), db.T_max.copy())
