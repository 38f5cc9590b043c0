"""Report sections on the hand as equations: parameters, moment arms, modes, closing, grasp force."""

from __future__ import annotations

import numpy as np

from tendon_model.design import DESIGN_SPACE, OPTIMIZED, GripperDesign

from ... import plotting as F
from ..document import Section
from ._context import ReportContext, _fmt, _mm


def build_parameters(ctx: ReportContext, sec: Section) -> None:
    """Parameter table in mm against the paper's bounds and optimum."""
    d = ctx.design
    paper = GripperDesign.paper_optimum()
    viol = DESIGN_SPACE.violations(d)
    inside = not viol
    sec.paragraphs.append(
        f"Design '{ctx.label}' {'lies inside' if inside else 'lies OUTSIDE'} the paper's search box "
        "(Table I). Lengths are in mm, the slider spring rate in N/mm, forces in N. The upper bound of "
        "r_I depends on R_I (r_I <= R_I - delta), so it is given for this design's R_I."
    )
    rows, flags = [], []
    bounds = {n: (lo, hi, u) for n, lo, hi, u in DESIGN_SPACE.bounds_mm()}
    for n in OPTIMIZED:
        lo, hi, u = bounds[n]
        if n == "r_I":
            hi = _mm("r_I", DESIGN_SPACE.r_I_upper(d.R_I))
        v = _mm(n, getattr(d, n))
        p = _mm(n, getattr(paper, n))
        ok = lo - 1e-9 <= v <= hi + 1e-9
        where = "at lower bound" if abs(v - lo) < 1e-9 else ("at upper bound" if abs(v - hi) < 1e-9 else "")
        rows.append(
            [
                n,
                u,
                _fmt(v, 4),
                _fmt(lo, 4),
                _fmt(hi, 4),
                _fmt(p, 4),
                ("yes" if ok else "NO") + (f" ({where})" if where and ok else ""),
            ]
        )
        flags.append("" if ok else "bad")
    sec.add_table(
        "parameters",
        "The eight optimized parameters (paper eq. 1) against Table I.",
        ["parameter", "unit", "this design", "lower", "upper", "paper optimum", "inside bounds"],
        rows,
        flags,
    )
    if viol:
        sec.note("Outside the paper's bounds: " + "; ".join(viol) + ".")
    const_rows = []
    descr = {
        "delta": ("pulley margin (r_M = R_M - delta)", "mm"),
        "k_e": ("extension spring rate", "N m/rad"),
        "theta_e_ofs": ("extension spring pretension", "rad"),
        "theta_ofs": ("finger attach angle", "rad"),
        "T_max": ("maximum motor tension", "N"),
        "x_max": ("slider stroke (not in the paper)", "mm"),
        "link_thickness": ("PP and DP thickness", "mm"),
        "tip_radius": ("crawler tip radius", "mm"),
    }
    for n, (text, unit) in descr.items():
        const_rows.append([n, text, unit, _fmt(_mm(n, getattr(d, n)), 4), _fmt(_mm(n, getattr(paper, n)), 4)])
    sec.add_table(
        "constants",
        "Constants of the model (paper values or this project's defaults).",
        ["constant", "meaning", "unit", "this design", "paper / default"],
        const_rows,
    )
    if d.literal_mp_spring or d.literal_stopper:
        sec.note(
            "This design uses the literal reading of the paper's eq. 7-10 "
            f"(literal_mp_spring={d.literal_mp_spring}, literal_stopper={d.literal_stopper})."
        )


def build_transmission(ctx: ReportContext, sec: Section) -> None:
    """Moment arms of the tendon runs against joint angle (from the compiled eq. 1)."""
    d = ctx.design
    sec.paragraphs.append(
        "The tendon crosses each joint twice: a direct run whose routing points sit sqrt(2)*R from the joint "
        "centre (moment arm R*sqrt(1 + sin theta), derived symbolically from the chord length) and a pulley "
        "run of radius r. The moment arms below are read off the compiled eq. 1 as torque per newton of "
        "tension, so they are the model's own numbers, not a retyped formula."
    )
    with sec.attempt("the moment-arm figure"):
        from tendon_model.compiled import actuation_from_tensions

        th = np.linspace(0.0, d.theta_ofs, 121)
        q = np.zeros((th.size, 5))
        q[:, 0] = q[:, 1] = q[:, 2] = q[:, 3] = th
        per_tm = actuation_from_tensions(d, q, 1.0, 0.0)
        per_ts = actuation_from_tensions(d, q, 0.0, 1.0)
        arms = {
            "MP: finger 1 (direct + pulley)": per_tm[:, 0],
            "MP: finger 2, motor side": per_tm[:, 2],
            "MP: finger 2, slider side": per_ts[:, 2],
            "IP: finger 1 (direct - pulley)": per_tm[:, 1],
            "IP: finger 2, motor side": per_tm[:, 3],
            "IP: finger 2, slider side": per_ts[:, 3],
        }
        fig = F.moment_arms_figure(th, arms)
        sec.add_figure(
            "moment-arms",
            "Moment arms against joint flexion",
            "Torque per newton of tendon tension (mm = N mm/N) at each joint as the joint flexes. Finger 1's "
            "IP arm is the small difference R_I*sqrt(1+sin theta_I) - r_I: the paper found that a large "
            "distal "
            f"arm ejects objects (here R_I - r_I = {1e3 * (d.R_I - d.r_I):.1f} mm at full extension). On "
            "finger 2 the slider-side run adds r_M at the MP and takes r_I at the IP once the slider carries "
            "tension.",
            fig,
        )
        ctx.cache["moment_arms"] = arms


def build_modes(ctx: ReportContext, sec: Section) -> None:
    """Joint torques, slider position and tension against motor tension, mode bands shaded."""
    d = ctx.design
    T_b, T_c = d.T_pt, d.T_pt + d.k_s * d.x_max
    sec.paragraphs.append(
        "As the motor tension T_m rises the slider stays on its pretension (mode a: parallel approach), "
        "then yields and lets the crawler pull (mode b), then hits its end stop (mode c: a plain "
        f"underactuated gripper). With an unloaded crawler the switches sit at T_pt = {T_b:.1f} N and "
        f"T_pt + k_s*x_max = {T_c:.1f} N; T_max = {d.T_max:.0f} N."
    )
    if T_c > d.T_max:
        sec.note(
            f"The slider never reaches its end within T_max: mode (c) needs {T_c:.1f} N > {d.T_max:.0f} N."
        )
    with sec.attempt("the mode curve (tendon_model.statics.modes.mode_curve)"):
        fig, res = F.mode_curve_of(d)
        ctx.cache["mode_curve"] = res
        Tb, Tc = float(res.T_switch_b), float(res.T_switch_c)
        sec.add_figure(
            "mode-curve",
            "Joint torques, slider position and tension against motor tension",
            f"Unloaded crawler, hand closing in the air; the model's switches at {Tb:.1f} N and "
            f"{_fmt(Tc, 3)} N (dashed). Top: tendon torque at each joint at the equilibrium posture. With a "
            "free belt T_s = T_m, so finger 2's slider-side arms make its torques equal finger 1's (the "
            "lines "
            "coincide); the IP torques stay small because the IP arm R_I*sqrt(1+sin theta_I) - r_I is small, "
            "which is what keeps a distal contact from ejecting the object. Bottom left: the slider stays at "
            "0 "
            "in (a), yields at 1/k_s per newton in (b) and sits at x_max in (c); the width of band (b) is "
            "the "
            "crawler's travel budget. Bottom right: the slider-side tension equals T_m for a free belt.",
            fig,
        )
        if not np.all(res.converged):
            sec.note(f"{int(np.sum(~np.asarray(res.converged)))} mode-curve equilibria did not converge.")


def build_closing(ctx: ReportContext, sec: Section) -> None:
    """The free closing path drawn on the finger geometry; aperture and tip height against tension."""
    d = ctx.design
    sec.paragraphs.append(
        "Free closing: no object, the palm held still, T_m ramped from 0 to T_max quasi-statically. The MP "
        "joints leave their hard stop once the tendon beats the extension springs' pretension; the "
        "parallel-link stopper keeps the DPs vertical until the IP torque balance releases it."
    )
    with sec.attempt("the free closing path (tendon_model.statics.closing.free_closing)"):
        from tendon_model.statics.closing import TIP_CLEARANCE

        fig, res = F.closing_path_of(d)
        ctx.cache["free_closing"] = res
        T = np.asarray(res.T_m, dtype=float)
        ap = np.asarray(res.aperture)
        closed = np.flatnonzero(ap <= 1e-6)
        end = (
            f"the DPs meet at T_m = {T[closed[0]]:.1f} N"
            if closed.size
            else f"the fingers do not meet by T_max (aperture {1e3 * float(ap[-1]):.0f} mm left)"
        )
        phases = list(dict.fromkeys(str(p) for p in np.asarray(res.phase)))
        sec.add_figure(
            "closing-path",
            "Free closing path, aperture and fingertip height",
            "Left: the two fingers (joints as dots) at five MP angles with the palm held where the tips "
            "start "
            f"{1e3 * TIP_CLEARANCE:g} mm above the ground (grey line); fingertip paths dotted; finger 2 "
            f"(left) carries the crawler. Middle: the gap between the DP inner faces; {end}. Right: height "
            "of each DP's lowest point with the palm fixed (solid) and the palm rise that keeps the lower "
            "tip "
            "clear (dashed): it is why the trial protocol lifts the palm while closing. Beyond the range "
            f"shown nothing moves. Phases along the ramp: {', '.join(phases)}.",
            fig,
        )
        if not np.all(res.converged):
            sec.note(f"{int(np.sum(~np.asarray(res.converged)))} free-closing equilibria did not converge.")


def build_grasp_force(ctx: ReportContext, sec: Section) -> None:
    """Parallel grasp force against object width at T_max with the paper's reference band."""
    d = ctx.design
    sec.paragraphs.append(
        "A parallel (fingertip) grasp of an object of width w held between the two DPs, at T_max with the "
        "crawler free to slide. The paper measured its prototype's parallel grasp force at 100 N tension as "
        "flat against object size and above 20 N; the shaded band is that reference."
    )
    with sec.attempt("the grasp force curve (tendon_model.statics.grasp.parallel_grasp)"):
        from tendon_model.kinematics import aperture, initial_pose

        fig, w, free, blocked = F.grasp_force_of(d)
        ctx.cache["parallel_grasp"] = free
        rest = float(aperture(d, initial_pose(d)))
        f = np.where(np.asarray(free.feasible, dtype=bool), np.asarray(free.force, dtype=float), np.nan)
        ok = np.isfinite(f) & (f > 0)
        paper_w = np.array([0.008, 0.020, 0.050, 0.080, 0.150])
        f_obj = np.interp(paper_w, w[ok], f[ok]) if ok.sum() > 1 else np.full(paper_w.shape, np.nan)
        summary = (
            f"Over the paper's object widths (8-150 mm) the free-crawler force spans "
            f"{np.nanmin(f_obj):.1f}-{np.nanmax(f_obj):.1f} N (ratio "
            f"{np.nanmin(f_obj) / np.nanmax(f_obj):.2f})"
            if np.all(np.isfinite(f_obj))
            else "No width of the paper's objects is graspable"
        )
        sec.add_figure(
            "grasp-force",
            "Parallel grasp force against object width",
            f"Normal force on each DP at T_m = {d.T_max:.0f} N, contact at mid-DP, widths up to the rest "
            f"aperture {1e3 * rest:.0f} mm. {summary}. A flat curve above the green band means small and "
            "large "
            "objects are pinched alike. With the belt free both fingers push equally; with the belt gripped "
            "by the object the slider side changes finger 2's torques, and an object free to slide moves "
            "sideways until the two forces balance. The force rises for wide objects as the PPs approach "
            "horizontal (toggle). Red-shaded widths: no parallel grasp (the stopper cannot hold or no "
            "posture reaches the width).",
            fig,
        )
        ctx.cache["grasp_force_objects"] = (paper_w, f_obj)
        rows = [[f"{1e3 * wi:.0f}", _fmt(fi, 3)] for wi, fi in zip(paper_w, f_obj, strict=True)]
        sec.add_table(
            "grasp-force",
            f"Free-crawler parallel grasp force at T_m = {d.T_max:.0f} N at the widths "
            "of the paper's objects.",
            ["width (mm)", "force (N)"],
            rows,
        )
