"""Slider modes over a tension ramp: (a) slider at rest, (b) moving (crawler pulls), (c) at its end.

Two belt conditions:

* ``crawler="free"`` (unloaded crawler): the belt's balance ``T_m - T_s = 0``
  sets the tendon-end displacement ``x_t`` so that the slider law of
  :func:`tendon_model.compiled.slider_state` returns ``T_s = T_m``; the slider
  law is inverted numerically (it is monotone in ``x_t``), so the mode
  boundaries come from the compiled model, not from a retyped formula. They
  fall at ``T_m = T_pt`` and ``T_m = T_pt + k_s*x_max`` (paper, Sec. III), which
  the tests check.
* ``crawler="blocked"``: the belt is held at ``theta_c`` (default 0, its
  initial position). Then ``x_t = theta_c + r_I*theta_I2 - r_M*theta_M2 + x_ofs``
  follows finger 2's posture, and ``T_s`` (hence finger 2's torques) follows
  ``x_t``: the two are solved together by :mod:`~tendon_model.statics.solvers`.
  The fingers then close unequally, so instead of the DP-DP contact each DP's
  tip is kept on its side of the hand's centre line (``midline_force``).
  Flexing finger 2 (``theta_M2`` up) pulls ``x_t`` below 0 and the slider-side
  run goes slack (``T_s = 0``): with the belt held at its start, finger 2 closes
  on the motor-side run alone.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .. import compiled
from ..design import DesignBatch, GripperDesign
from ..errors import CrawlergripError
from ._model import PairedBatch, as_paired, free_tension, has_capstan
from .closing import FreeClosingResult, _assemble, _initial_guess, free_closing
from .parallel import parallel_path, parallel_posture
from .problem import HandProblem, check_crawler
from .solvers import check_solver, continuation, solve_equilibrium

__all__ = ["ModeCurve", "mode_curve", "free_switch_tensions", "switch_tensions_at"]


def free_switch_tensions(db: PairedBatch):
    """Tensions at which an unloaded crawler switches a -> b and b -> c, N, shape (N,).

    The slider law (eq. 3-6, :func:`tendon_model.slider.slider_expressions`) is
    piecewise linear in ``x_t``: mode a ends where ``x~_s = (K*x_t - T_pt)/(K + k_s)``
    reaches 0, where ``T_s = K*x_t = T_pt``, and mode b where ``x~_s`` reaches
    ``x_max``, where ``T_s = K*(x_t - x_max) = T_pt + k_s*x_max``. So the slider
    tensions at the switches are closed-form: ``T_pt + sigma*F_sl`` and that plus
    ``k_s*x_max`` (:meth:`PairedBatch.column` shifts the pretension by the slider's
    friction). The compiled law gives the same numbers (tested against a bisection
    on it). Releasing, a slider whose friction exceeds its pretension never
    returns: its a-switch tension is then zero or negative. A free belt has
    ``T_s = T_m`` without capstan friction; with it ``T_s = T_m*a_m/a_s`` at the hand's posture,
    so the motor tension is found
    by a fixed-point iteration on the free-closing posture at that tension.
    """
    T_b = np.asarray(db.column("T_pt", 1), dtype=float)
    out = [T_b, T_b + db.k_s * db.x_max]
    if not has_capstan(db):
        return out[0], out[1]
    Ts = np.stack(out, axis=1)  # (N, 2) slider tensions at the switches
    T = Ts.copy()
    for _ in range(8):
        q = _free_postures(db, T)
        ratio = free_tension(db, q, 1.0)
        T_new = Ts / ratio
        if np.all(np.abs(T_new - T) <= 1e-9 * np.maximum(1.0, T)):
            T = T_new
            break
        T = T_new
    return T[:, 0], T[:, 1]


def _free_postures(db: PairedBatch, T: np.ndarray) -> np.ndarray:
    """Free-closing states at per-design tensions ``T`` (shape (N, K)) on the parallel path, (N, K, 5).

    The posture where the running-maximum tension of :func:`parallel_path` reaches ``T``
    (the end of the path, e.g. fingers met, above it). Exact while the stopper holds, as it
    does at the switch tensions of the paper's design; a design whose stopper releases
    first gets the parallel posture as an approximation of its curled one.
    """
    path = parallel_path(db)
    th = np.empty(T.shape)
    for i in range(len(db)):
        tp, tm = path.tension_path[i], path.theta_M[i]
        ok = np.isfinite(tp)
        th[i] = np.interp(T[i], tp[ok], tm[ok]) if ok.any() else 0.0
    return parallel_posture(db, th)


def switch_tensions_at(
    design: GripperDesign | DesignBatch,
    q: np.ndarray,
    load: float | np.ndarray = 0.0,
    direction: str = "closing",
) -> tuple[np.ndarray, np.ndarray]:
    """Motor tensions of the a -> b and b -> c switches with the hand held at ``q`` and the belt loaded.

    The slider moves once its tension reaches ``T_pt + sigma*F_sl`` and stops at
    ``T_pt + sigma*F_sl + k_s*x_max``; the belt's balance with a load ``F``
    resisting it (the object, N) is ``a_m*T_m - a_s*T_s = F`` (capstan factors
    of :func:`tendon_model.compiled.belt_factors` at ``q``), so

        T_m = (a_s*T_s + F) / a_m.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s); ``mu_t`` and ``F_sl`` are read from it.
    q : array_like, shape (5,) or (N, 5)
        Hand state (rad, m): one per design (paired).
    load : float or array_like
        Force the object applies against the belt, N (0: unloaded crawler).
    direction : {"closing", "releasing"}
        Loading path.

    Returns
    -------
    (T_switch_b, T_switch_c) : tuple of numpy.ndarray
        Motor tensions, N, shape (N,) (scalars as 0-d arrays for one design).
    """
    db, single = as_paired(design, direction)
    q = np.asarray(q, dtype=float)
    q = np.broadcast_to(q.reshape((-1, 5)) if q.ndim > 1 else q, (len(db), 5))
    a = compiled.belt_factors(db, q, db.sigma)
    a_m, a_s = a[..., 0], a[..., 1]
    T_pt = db.column("T_pt", 1)
    Tb = (a_s * T_pt + load) / a_m
    Tc = (a_s * (T_pt + db.k_s * db.x_max) + load) / a_m
    if single:
        return Tb[0], Tc[0]
    return Tb, Tc


@dataclass
class ModeCurve:
    """Slider mode along a tension ramp; arrays ``(M,)`` (one design) or ``(N, M)``, SI.

    Attributes
    ----------
    T_m : numpy.ndarray
        Motor-side tension, N.
    mode : numpy.ndarray of str
        "a", "b" or "c".
    x_s, x_t : numpy.ndarray
        Slider position and tendon-end displacement, m.
    T_s : numpy.ndarray
        Slider-side tension, N.
    theta_c : numpy.ndarray
        Belt position, m.
    slack : numpy.ndarray of bool
        The slider-side run is slack (``T_s = 0`` while ``T_m > 0``).
    q : numpy.ndarray, (..., 5)
        Equilibrium state (rad, m).
    T_switch_b, T_switch_c : numpy.ndarray
        Tensions of the a -> b and b -> c switches, N (per design; inf if not reached;
        for "blocked" they are read off the sampled ramp, to its resolution).
    crawler : str
    closing : FreeClosingResult
        The full equilibria behind the curve.
    converged : numpy.ndarray of bool
    """

    T_m: np.ndarray
    mode: np.ndarray
    x_s: np.ndarray
    x_t: np.ndarray
    T_s: np.ndarray
    theta_c: np.ndarray
    slack: np.ndarray
    q: np.ndarray
    T_switch_b: np.ndarray
    T_switch_c: np.ndarray
    crawler: str
    closing: FreeClosingResult
    converged: np.ndarray

    def to_dict(self) -> dict:
        """Fields as a dict (the closing result as a nested dict)."""
        return asdict(self)


def mode_curve(
    design: GripperDesign | DesignBatch,
    T_m: np.ndarray | float,
    crawler: str = "free",
    theta_c: float | np.ndarray = 0.0,
    solver: str = "newton",
    *,
    direction: str | None = None,
    mu_t=None,
    F_sl=None,
    tau_f=None,
) -> ModeCurve:
    """Slider mode, slider position and tensions along a ramp of motor tension, hand closing in the air.

    Parameters
    ----------
    design : GripperDesign or DesignBatch
        The design(s).
    T_m : float or array_like, shape (M,)
        Motor-side tensions, N (>= 0).
    crawler : {"free", "blocked"}
        Unloaded belt (``T_s = T_m``) or belt held at ``theta_c``.
    theta_c : float or array_like, shape (N,)
        Belt position for ``"blocked"``, m.
    solver : {"newton", "scipy", "casadi"}
        Backend of the joint equilibrium.
    direction : {"closing", "releasing"}, optional
        Loading path of the friction terms: the ramp rising (default) or falling.
        The switches of a rising and a falling ramp differ (hysteresis).
    mu_t, F_sl, tau_f : float or array_like, optional
        Friction constants replacing the design's (docs/model.md).

    Returns
    -------
    ModeCurve
    """
    check_crawler(crawler)
    check_solver(solver)
    db, single = as_paired(design, direction, mu_t, F_sl, tau_f)
    T = np.atleast_1d(np.asarray(T_m, dtype=float))
    if T.ndim != 1 or np.any(~np.isfinite(T)) or np.any(T < 0):
        raise CrawlergripError("T_m must be a 1-D array of finite tensions >= 0 N")
    N, M = len(db), len(T)
    if crawler == "free":
        fc = free_closing(db, T, solver=solver)
        Tb, Tc = free_switch_tensions(db)
    else:
        TT = np.broadcast_to(T, (N, M))
        tc = np.broadcast_to(
            np.asarray(theta_c, dtype=float).reshape(-1, 1)
            if np.ndim(theta_c)
            else np.asarray(theta_c, dtype=float),
            (N, M),
        )
        z0, a0 = _initial_guess(db, parallel_path(db), TT)
        # Fingers close unequally: keep each DP on its side of the centre line.
        a0 = np.concatenate([a0[..., :4], a0[..., 4:5], a0[..., 4:5], a0[..., 5:]], axis=-1)
        pb = HandProblem(db, TT, "blocked", tc, midline=True)
        eq = solve_equilibrium(pb, z0, a0, solver=solver)
        if not eq.converged.all():
            eq = continuation(pb, eq, solver)
        fc = _assemble(db, pb, eq, None)
        Tb = _first_crossing(T, fc.mode != "a")
        Tc = _first_crossing(T, fc.mode == "c")
    slack = (fc.T_s <= 0) & (fc.T_m > 0)
    out = ModeCurve(
        fc.T_m, fc.mode, fc.x_s, fc.x_t, fc.T_s, fc.q[..., 4], slack, fc.q, Tb, Tc, crawler, fc, fc.converged
    )
    if single:
        fcs = FreeClosingResult(**{k: v[0] for k, v in asdict(fc).items()})
        vals = {f: getattr(out, f) for f in ModeCurve.__dataclass_fields__}
        vals = {f: (v if f in ("crawler", "closing") else v[0]) for f, v in vals.items()}
        vals["closing"] = fcs
        out = ModeCurve(**vals)
    return out


def _first_crossing(T: np.ndarray, flag: np.ndarray) -> np.ndarray:
    """First tension of each row where ``flag`` holds (inf if never), N."""
    order = np.argsort(T)
    f = flag[:, order]
    has = f.any(axis=1)
    return np.where(has, T[order][np.argmax(f, axis=1)], np.inf)
