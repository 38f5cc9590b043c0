"""Report section on transmission friction, and the tension-along-the-tendon figure.

:func:`build_friction` follows the builders of :mod:`analysis.report.sections`
(``builder(ctx, sec)``): for a design with non-zero friction constants
(``mu_t``, ``F_sl``, ``tau_f``; docs/model.md, "Transmission friction") it
shows the constants, the parallel-grasp force against width at ``T_max`` with
and without them, the unloaded switch tensions with and without them, and the
tension along the tendon path. A frictionless design gets no content (status
``"skipped"``). :class:`~analysis.report.sections.ReportContext` has no field
for measurements, so the section cannot show calibration data; it reports the
design's constants as they are (for example those written by
``crawlergrip calibrate --out``).

:func:`tension_path_figure` draws the tension of an unloaded belt along the
path from the motor to the slider (``docs/make_friction_figure.py`` uses it for
``docs/images/tendon_tension_friction.png``).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from tendon_model.design import GripperDesign

from .. import plotting as F
from .document import Section

__all__ = ["build_friction", "has_friction", "path_wraps", "tension_path_figure"]

#: Friction constants of a design: name, unit, what it is.
FRICTION_FIELDS: tuple[tuple[str, str, str], ...] = (
    ("mu_t", "1", "capstan coefficient of the tendon on its routing"),
    ("F_sl", "N", "Coulomb friction of the slider"),
    ("tau_f", "N m", "Coulomb friction of each joint"),
)


def has_friction(design: GripperDesign) -> bool:
    """True when any of the design's friction constants ``mu_t``, ``F_sl``, ``tau_f`` is non-zero."""
    return any(getattr(design, n) != 0 for n, _, _ in FRICTION_FIELDS)


def frictionless(design: GripperDesign) -> GripperDesign:
    """The design with its friction constants set to 0 (the paper's model)."""
    return design.replace(mu_t=0.0, F_sl=0.0, tau_f=0.0)


@lru_cache(maxsize=1)
def _wrap_function():
    import sympy as sp

    from tendon_model import symbolic as sym

    path = sym.tendon_path(sym.Q)
    names = tuple(pc.name for pc in path)
    f = sp.lambdify((*sym.Q, sym.P["theta_ofs"]), [pc.wrap for pc in path], modules="numpy")
    return names, f


def path_wraps(design: GripperDesign, q: np.ndarray) -> tuple[tuple[str, ...], np.ndarray]:
    """Names and wrap angles of the pieces of the tendon path at one state, motor first.

    Parameters
    ----------
    design : GripperDesign
        The design (its ``theta_ofs`` sets the palm's turns).
    q : array_like, shape (5,)
        State (rad, rad, rad, rad, m).

    Returns
    -------
    (names, wraps) : tuple of tuple of str and numpy.ndarray
        Piece names of :func:`tendon_model.symbolic.tendon_path` and their wraps, rad.
    """
    names, f = _wrap_function()
    q = np.asarray(q, dtype=float).reshape(5)
    w = np.array([float(v) for v in f(*q, design.theta_ofs)], dtype=float)
    return names, w


def tension_path_figure(
    design: GripperDesign,
    postures: Sequence[tuple[str, np.ndarray]],
    mus: Sequence[float] = (0.0, 0.05, 0.1),
):
    """Tension of an unloaded tendon along its path, motor to slider, per ``T_m``, closing.

    Sliding towards the motor (tension rising), the tension falls by
    ``exp(-mu_t*phi)`` across each wrap ``phi``; with the belt unloaded the
    contact face passes it on unchanged, so the whole path is one capstan and
    the slider sees ``T_m*exp(-mu_t*Phi)``.

    Parameters
    ----------
    design : GripperDesign
        The design (geometry; its own ``mu_t`` is not used).
    postures : sequence of (str, array_like)
        Named states (rad, m), one panel each.
    mus : sequence of float
        Capstan coefficients to draw.

    Returns
    -------
    matplotlib.figure.Figure
    """
    paths = [(title, *path_wraps(design, q)) for title, q in postures]
    return F.tension_decay_figure(paths, mus)


def _measured_forces(path: str, T_max: float) -> tuple[np.ndarray, np.ndarray, str] | None:
    """(widths m, forces N, file name) of the grasp-force measurements at ``T_max``, or None."""
    from analysis.calibrate import read_measurements

    m = read_measurements(path)
    sel = (m.quantity == "grasp_force") & np.isclose(m.T_m, T_max) & (m.direction == "closing")
    return (m.width[sel], m.value[sel], Path(path).name) if sel.any() else None


def _fmt(v: float) -> str:
    return "inf" if not np.isfinite(v) else f"{v:.4g}"


def build_friction(ctx: Any, sec: Section) -> None:
    """Transmission friction of the design: constants, grasp force and switch tensions with and without.

    Parameters
    ----------
    ctx : analysis.report.sections.ReportContext
        Its ``design`` is reported on.
    sec : Section
        Filled in place; ``status = "skipped"`` with a note for a frictionless design.
    """
    d = ctx.design
    meas_path = getattr(ctx, "measurements", None)
    if not has_friction(d) and meas_path is None:
        sec.status = "skipped"
        sec.note(
            "The design has no transmission friction (mu_t = F_sl = tau_f = 0, the paper's model); "
            "fit some with crawlergrip calibrate to compare."
        )
        return
    d0 = frictionless(d)
    sec.paragraphs.append(
        "The design carries transmission friction (docs/model.md, 'Transmission friction'): a capstan "
        "coefficient of the tendon on its routing, Coulomb friction of the slider and of each joint. "
        "Quasi-statics take the closing direction (tension rising). Below, the same design with and "
        "without them."
    )
    sec.add_table(
        "friction-constants",
        "Friction constants of the design.",
        ["constant", "value", "unit", "what"],
        [[n, f"{getattr(d, n):.4g}", u, what] for n, u, what in FRICTION_FIELDS],
    )
    with sec.attempt("the grasp force with and without friction (tendon_model.statics.parallel_grasp)"):
        from tendon_model.kinematics import aperture, initial_pose
        from tendon_model.statics import parallel_grasp

        rest = float(aperture(d, initial_pose(d)))
        w = np.linspace(0.004, max(0.01, rest - 0.002), 60)
        f0 = np.asarray(parallel_grasp(d0, w, d.T_max).force, dtype=float)
        f1 = np.asarray(parallel_grasp(d, w, d.T_max).force, dtype=float)
        ok = np.isfinite(f0) & np.isfinite(f1) & (f0 > 0)
        ratio = f1[ok] / f0[ok]
        meas = _measured_forces(meas_path, d.T_max) if meas_path is not None else None
        sec.add_figure(
            "friction-grasp-force",
            "Parallel grasp force with and without friction",
            f"Normal force on each DP at T_m = {d.T_max:.0f} N, contact at mid-DP, free crawler. "
            + (
                f"With friction the force is {ratio.min():.2f}-{ratio.max():.2f} of the frictionless one "
                "over the graspable widths. "
                if ratio.size
                else ""
            )
            + "Green band: the prototype's measured 'above 20 N' (paper, Fig. 7)."
            + (f" Points: the grasp forces measured at {d.T_max:.0f} N in {meas[2]}." if meas else ""),
            F.friction_grasp_figure(
                w,
                f0,
                f1,
                f"with friction (mu_t = {d.mu_t:.3g}, F_sl = {d.F_sl:.3g} N, tau_f = {d.tau_f:.3g} N m)",
                d.T_max,
                meas,
            ),
        )
    if meas_path is not None:
        with sec.attempt(f"the measurements of {meas_path} against the model (analysis.calibrate.predict)"):
            from analysis.calibrate import predict, read_measurements

            m = read_measurements(meas_path)
            model, model0 = predict(d, m), predict(d0, m)
            show = {"N": (1.0, "N"), "rad": (57.29577951308232, "deg")}
            rows = []
            for r, a, b in zip(m.rows(), model, model0, strict=True):
                f, u = show[r["unit"]]
                where = f"{r['width_m'] * 1e3:g} mm" if np.isfinite(r["width_m"]) else "-"
                at = f"{r['T_m_N']:g} N" if np.isfinite(r["T_m_N"]) else "-"
                rows.append(
                    [
                        r["quantity"],
                        where,
                        at,
                        r["direction"],
                        f"{r['value'] * f:.4g}",
                        f"{a * f:.4g}",
                        f"{b * f:.4g}",
                        u,
                    ]
                )
            sec.add_table(
                "friction-measurements",
                f"Measurements of {Path(meas_path).name} against the model with this design's friction "
                "and without it.",
                ["quantity", "width", "T_m", "direction", "measured", "model", "frictionless", "unit"],
                rows,
            )
    with sec.attempt("the switch tensions with and without friction (tendon_model.statics.design_metrics)"):
        from tendon_model.statics import design_metrics

        keys = ("T_switch_b", "T_switch_c", "grasp_force_min", "draw_in_band_low", "draw_in_band_high")
        m0, m1 = design_metrics(d0), design_metrics(d)
        rows = [[k, _fmt(float(m0[k][0])), _fmt(float(m1[k][0])), "N"] for k in keys]
        ctx.cache["friction_switches"] = {k: (float(m0[k][0]), float(m1[k][0])) for k in keys}
        Tc = float(m1["T_switch_c"][0])
        sec.add_table(
            "friction-switches",
            "Unloaded switch tensions (a -> b, b -> c), the smallest parallel-grasp force and the "
            f"draw-in band, without and with friction, at T_max = {d.T_max:.0f} N. "
            + (
                "With friction the slider does not reach its end within T_max."
                if Tc > d.T_max
                else "With friction the slider still reaches its end within T_max."
            ),
            ["metric", "frictionless", "with friction", "unit"],
            rows,
            flags=["bad" if (k.startswith("T_switch") and float(m1[k][0]) > d.T_max) else "" for k in keys],
        )
    with sec.attempt("the tension along the tendon (tendon_model.symbolic.tendon_path)"):
        from tendon_model.kinematics import initial_pose
        from tendon_model.statics import free_closing

        q_closed = free_closing(d0, d.T_max).q[0]
        mus = sorted({0.0, round(float(d.mu_t), 4)}) if d.mu_t > 0 else [0.0, 0.05, 0.1]
        fig = tension_path_figure(
            d,
            [("rest posture", initial_pose(d)), (f"closed in the air at {d.T_max:.0f} N", q_closed)],
            mus,
        )
        sec.add_figure(
            "friction-tension-path",
            "Tension along the tendon, motor to slider",
            "An unloaded tendon sliding towards the motor loses exp(-mu_t*phi) across each wrap phi "
            "(labels: the pieces of the path). The slider's tension per T_m sets the unloaded switch "
            "tensions: T_m = (T_pt + F_sl)*exp(mu_t*Phi).",
            fig,
            wide=True,
        )
