"""The report's sections: each builder computes with the public APIs and fills a :class:`Section`.

A builder is ``build_<key>(ctx, sec)``. It calls the packages' public
functions (never their internals), turns the numbers into figures with
:mod:`analysis.plotting`, and writes captions that say what to read
from each figure. Every part that depends on an API runs inside
``sec.attempt(...)``: if the API is missing or raises, the report still builds
and shows a note in that place.

Units: SI in the computations; mm, N, N mm and degrees in tables and axes.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tendon_model.design import DESIGN_SPACE, MM_FIELDS, N_PER_MM_FIELDS, OPTIMIZED, GripperDesign

from .. import plotting as F
from .document import Section
from .findings import build_findings, conclusions, counts_text, outcome_counts, plural, simulate_command
from .friction import build_friction

__all__ = ["ReportContext", "SECTIONS", "SUMMARY", "CONCLUSIONS", "build_sections"]


@dataclass
class ReportContext:
    """Inputs and shared, cached results of one report build.

    Attributes
    ----------
    design : GripperDesign
        The design reported on.
    label : str
        How the design was named (``"paper"`` or a file name).
    study, storage : str or None
        Optuna study name and storage URL, when the report covers a study.
    trials : int
        Simulated trials per object.
    seed : int
        Base seed of the trials and of the sensitivity samples.
    quick : bool
        Smaller samples and fewer trials, for a fast look.
    executor : concurrent.futures.Executor or None
        Where to run simulated trials.
    facts : dict
        Facts for the report header (time step, versions), filled by builders.
    cache : dict
        Results shared between sections.
    on_section : callable or None
        ``on_section(title)`` just before each section is built (progress display).
    measurements : str or None
        A measurement CSV of a prototype (:func:`analysis.calibrate.read_measurements`),
        shown against the model in the transmission-friction section.
    """

    design: GripperDesign
    label: str
    study: str | None = None
    storage: str | None = None
    trials: int = 4
    seed: int = 0
    quick: bool = False
    executor: Any = None
    facts: dict[str, str] = field(default_factory=dict)
    cache: dict[str, Any] = field(default_factory=dict)
    on_section: Callable[[str], None] | None = None
    measurements: str | None = None


def _mm(name: str, v: float) -> float:
    return v * 1e3 if name in MM_FIELDS else (v * 1e-3 if name in N_PER_MM_FIELDS else v)


def _fmt(v: float, digits: int = 3) -> str:
    if v is None or not np.isfinite(v):
        return "-" if v is None or np.isnan(v) else ("inf" if v > 0 else "-inf")
    return f"{v:.{digits}g}"


# --------------------------------------------------------------------------------------
# 1. parameters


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


# --------------------------------------------------------------------------------------
# 2. transmission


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


# --------------------------------------------------------------------------------------
# 3. slider modes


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
        from tendon_model.compiled import actuation_from_tensions
        from tendon_model.statics.modes import mode_curve

        res = mode_curve(d, np.linspace(0.0, d.T_max, 201), crawler="free")
        ctx.cache["mode_curve"] = res
        T = np.asarray(res.T_m, dtype=float)
        tau = actuation_from_tensions(d, np.asarray(res.q, dtype=float), T, np.asarray(res.T_s, dtype=float))
        torques = {
            "MP finger 1": tau[:, 0],
            "IP finger 1": tau[:, 1],
            "MP finger 2": tau[:, 2],
            "IP finger 2": tau[:, 3],
        }
        Tb, Tc = float(res.T_switch_b), float(res.T_switch_c)
        fig = F.mode_curve_figure(
            T,
            torques,
            res.x_s,
            res.T_s,
            [str(m) for m in np.asarray(res.mode)],
            switches=[v for v in (Tb, Tc) if np.isfinite(v) and v <= d.T_max],
            T_max=d.T_max,
        )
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


# --------------------------------------------------------------------------------------
# 4. free closing


def build_closing(ctx: ReportContext, sec: Section) -> None:
    """The free closing path drawn on the finger geometry; aperture and tip height against tension."""
    d = ctx.design
    sec.paragraphs.append(
        "Free closing: no object, the palm held still, T_m ramped from 0 to T_max quasi-statically. The MP "
        "joints leave their hard stop once the tendon beats the extension springs' pretension; the "
        "parallel-link stopper keeps the DPs vertical until the IP torque balance releases it."
    )
    with sec.attempt("the free closing path (tendon_model.statics.closing.free_closing)"):
        from tendon_model.kinematics import finger_points, initial_pose, palm_height_for_tip_clearance
        from tendon_model.statics.closing import TIP_CLEARANCE, free_closing

        coarse = free_closing(d, np.linspace(0.0, d.T_max, 51))
        met = np.flatnonzero(np.asarray(coarse.aperture) <= 1e-6)
        T_end = float(coarse.T_m[met[0]]) if met.size else d.T_max
        T_hi = min(d.T_max, 1.25 * T_end)
        T = np.unique(np.r_[np.linspace(0.0, T_hi, 121), np.linspace(T_hi, d.T_max, 11)])
        res = free_closing(d, T)
        ctx.cache["free_closing"] = res
        q = np.asarray(res.q, dtype=float)
        y0 = float(palm_height_for_tip_clearance(d, initial_pose(d), TIP_CLEARANCE))
        pts = finger_points(d, q, y0)
        thM = q[:, 0]
        targets = np.linspace(0.0, thM.max(), 5)
        picks = sorted(set(int(np.flatnonzero(thM >= t - 1e-9)[0]) for t in targets))
        poses, labels = [], []
        for i in picks:
            poses.append(
                {
                    "finger1": np.array([pts.mp1[i], pts.ip1[i], pts.tip1[i]]),
                    "finger2": np.array([pts.mp2[i], pts.ip2[i], pts.tip2[i]]),
                }
            )
            labels.append(f"T_m = {T[i]:.1f} N, theta_M = {np.degrees(thM[i]):.0f} deg")
        tips = {"finger1": np.asarray(pts.tip1), "finger2": np.asarray(pts.tip2)}
        view = T <= T_hi
        fig = F.closing_path_figure(
            poses,
            tips,
            T[view],
            np.asarray(res.aperture)[view],
            np.asarray(res.fingertip_height)[view],
            labels,
            [str(m) for m in np.asarray(res.mode)[view]],
            palm_lift=np.asarray(res.palm_lift)[view],
        )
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


# --------------------------------------------------------------------------------------
# 5. parallel grasp force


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
        from tendon_model.statics.grasp import parallel_grasp

        rest = float(aperture(d, initial_pose(d)))
        w = np.linspace(0.004, max(0.01, rest - 0.002), 80)
        free = parallel_grasp(d, w, d.T_max, crawler="free")
        blocked = parallel_grasp(d, w, d.T_max, crawler="blocked")
        ctx.cache["parallel_grasp"] = free
        forces = {
            "free crawler (both fingers)": free.force,
            "blocked crawler: finger 1, centred": blocked.force_finger1,
            "blocked crawler: finger 2, centred": blocked.force_finger2,
            "blocked crawler: balanced pair": blocked.force,
        }
        holds = np.asarray(free.feasible, dtype=bool) & np.asarray(free.stopper_holds, dtype=bool)
        fig = F.grasp_force_figure(w, forces, holds, d.T_max)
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


# --------------------------------------------------------------------------------------
# 6. grasp-state map and crawler band


def build_ejection(ctx: ReportContext, sec: Section) -> None:
    """The grasp-state (ejection) map and the crawler draw-in band."""
    d = ctx.design
    sec.paragraphs.append(
        "An enveloping grasp touches the PP and the DP. Where a contact force would have to pull to balance "
        "the joint torques, the object is pushed out (ejected) instead: the map shows, over the contact "
        "positions on the two links, which contacts can hold. The second figure shows the tension band in "
        "which the crawler draws a pinched object in."
    )
    with sec.attempt("the grasp-state map (tendon_model.statics.contacts.grasp_state_map)"):
        from tendon_model.statics.contacts import GRASP_STATES, grasp_state_map

        grid = dict(
            theta_M=np.radians(np.linspace(40.0, 130.0, 10)),
            phi=np.radians(np.linspace(5.0, 80.0, 8)),
            s_P=np.linspace(0.08, 1.0, 12),
            s_D=np.linspace(0.08, 1.0, 12),
        )
        res = grasp_state_map(d, **grid)
        ctx.cache["grasp_state_map"] = res
        # For contrast, the same design with the opposite extreme of the distal moment arm R_I - r_I.
        small_arm = (d.R_I - d.r_I) <= 0.004
        R_I, r_I = (0.012, 0.004) if small_arm else (0.008, 0.008 - d.delta)
        other = d.replace(R_I=R_I, r_I=r_I)
        res2 = grasp_state_map(other, **grid)
        names = {k: v.replace("_", " ") for k, v in GRASP_STATES.items()}
        st1, st2 = np.asarray(res.state), np.asarray(res2.state)
        # Draw the contact map at the posture where the two designs differ most.
        diff = (st2 == 0).mean(axis=(2, 3)) - (st1 == 0).mean(axis=(2, 3))
        posture = tuple(int(v) for v in np.unravel_index(np.argmax(np.abs(diff)), diff.shape))
        fig = F.grasp_state_figure(
            [
                (f"this design (R_I - r_I = {1e3 * (d.R_I - d.r_I):.0f} mm)", res),
                (f"contrast: R_I = {1e3 * R_I:.0f}, r_I = {1e3 * r_I:.0f} mm", res2),
            ],
            names,
            posture,
        )

        def story(st: np.ndarray) -> str:
            bad = {names[k]: float(np.mean(st == k)) for k in names if k != 0 and np.any(st == k)}
            if not bad:
                return "all of it holds"
            worst = max(bad, key=bad.get)
            return (
                f"{100 * float(np.mean(st == 0)):.0f} % holds, the rest mostly '{worst}' "
                f"({100 * bad[worst]:.0f} %)"
            )

        sec.add_figure(
            "state-map",
            "Grasp-state (ejection) map",
            f"Enveloping grasps of finger 1 at T_m = {d.T_max:.0f} N with one PP and one DP contact, over "
            "closing postures (MP flexion, DP tilt past parallel) and contact positions. Left: the share of "
            "contact pairs at which both normal forces come out non-negative, so the grasp holds; right: the "
            "state of each contact pair at the marked posture ('ejects': the DP contact would have to pull, "
            "so the object is pushed out; 'pp lifts': the PP would have to pull, so the object rides out "
            "towards the fingertips). A panel that is solid green is a result, not a missing plot: every "
            "contact pair of every posture holds. The map covers straight PP and DP faces only; a pinch on "
            "the round fingertips (how the simulation ejects a cylinder) is outside it. "
            f"This design: {story(st1)}. The contrast design with the "
            f"{'largest' if small_arm else 'smallest'} distal moment arm of Table I: {story(st2)}. A larger "
            "distal arm loses more of the map, which is why the paper's optimum puts R_I at its lower "
            "bound.",
            fig,
        )

    with sec.attempt("the crawler draw-in band (tendon_model.statics.crawler.crawler_band)"):
        from tendon_model.kinematics import aperture, initial_pose
        from tendon_model.statics.crawler import crawler_band

        rest = float(aperture(d, initial_pose(d)))
        widths = np.linspace(0.005, min(0.200, rest - 0.005), 40)
        band = crawler_band(d, widths=widths)
        ctx.cache["crawler_band"] = band
        fig = F.crawler_band_figure(
            band.widths, band.T_low, band.T_high, band.contact_tension, d.T_max, band.travel, d.x_max
        )
        lo = np.asarray(band.T_low, dtype=float)
        hi = np.minimum(np.asarray(band.T_high, dtype=float), d.T_max)
        ok = np.isfinite(lo) & (lo < hi)
        if ok.any():
            where = (
                f"It draws in at {int(ok.sum())} of {ok.size} widths, starting at "
                f"{np.min(lo[ok]):.0f}-{np.max(lo[ok]):.0f} N"
            )
        else:
            where = "It draws in at none of the widths"
        sec.add_figure(
            "crawler-band",
            "Crawler draw-in band",
            f"An object pinched between the DPs (belt-object friction {band.mu_b:g}, finger-object "
            f"{band.mu_f:g}). The belt moves only while the slider moves (mode b) and then pushes the object "
            "with T_m - T_s; it draws the object in once that beats the friction on finger 1, and stops when "
            f"the slider reaches its end. {where}. Red-shaded widths: the belt cannot draw in before T_max "
            "(no root: the friction on finger 1 wins). Right: the belt travel available by T_max, at most "
            "the "
            "slider stroke.",
            fig,
        )
        if not np.all(band.converged):
            sec.note("Some crawler-band roots did not converge (widths without a root are shaded).")

    with sec.attempt("the draw-in reach of the paper's boxes (tendon_model.statics.box_reach)"):
        from tendon_model.statics import PAPER_BOXES, box_reach

        reach = box_reach(d, boxes=PAPER_BOXES)
        ctx.cache["box_reach"] = reach
        # What the statics' most direct lever does: a shorter DP brings the box's top face nearer the
        # PPs. One more box_reach at l_D's lower bound (Table I) tells the conclusions whether it helps.
        lD_lo = next(lo for n, lo, _hi, _u in DESIGN_SPACE.bounds_mm() if n == "l_D") * 1e-3
        alt = None
        if d.l_D > lD_lo + 1e-9 and not bool(np.all(reach.reachable)):
            alt = box_reach(d.replace(l_D=lD_lo), boxes=PAPER_BOXES)
            ctx.cache["box_reach_alt"] = (alt, f"l_D = {1e3 * lD_lo:.0f} mm (Table I lower bound)")
        rows, flags = [], []
        for j, (w, h) in enumerate(PAPER_BOXES):
            verdict = (
                "yes"
                if reach.reachable[j]
                else ("no: no lateral balance" if not reach.balanced[j] else "no: travel too short")
            )
            if not reach.transmittable[j]:
                verdict = "no: the belt slips"
            row = [
                f"box {1e3 * w:.0f} x {1e3 * h:.0f} mm",
                f"{1e3 * reach.rise_needed[j]:.0f}",
                reach.touches[j] or "-",
                f"{1e3 * reach.travel[j]:.1f}",
                verdict,
            ]
            if alt is not None:
                row += [f"{1e3 * alt.rise_needed[j]:.0f}", "yes" if alt.reachable[j] else "no"]
            rows.append(row)
            flags.append("good" if reach.reachable[j] else "bad")
        sec.add_table(
            "box-reach",
            "Can the crawler draw each paper box (lying flat) up to a PP? 'needed': the rise that "
            "brings the box's top face to a PP or the palm in the centred parallel pinch, with the lower "
            "tip 1 mm above the ground; 'travel': the crawler's travel by T_max against the box's "
            "weight. 'yes' needs enough travel, a belt that does not slip and a lateral balance of the "
            "two fingers when the draw-in starts (without one, finger 1 pushes the box towards finger "
            "2). A necessary condition for a power grasp by draw-in, not a sufficient one: a box that "
            "turns on the way can reach a PP "
            "sooner or later (see docs/simulation.md). The last two columns: the same design with the "
            "shortest DP of Table I.",
            ["box", "needed (mm)", "meets", "travel (mm)", "reachable"]
            + ([f"needed at l_D = {1e3 * lD_lo:.0f} mm (mm)", "reachable then"] if alt is not None else []),
            rows,
            flags,
        )


# --------------------------------------------------------------------------------------
# 7. sensitivity


def build_sensitivity(ctx: ReportContext, sec: Section) -> None:
    """Local elasticities and Sobol indices of the statics metrics."""
    sec.paragraphs.append(
        "How the quasi-static metrics respond to the eight parameters: local elasticities "
        "(d ln metric / d ln parameter at this design; +1 means a 1 % increase of the parameter raises the "
        "metric by 1 %) and global Sobol indices over the whole Table I box (S1: the share of variance a "
        "parameter explains alone; ST: including its interactions)."
    )
    with sec.attempt("the local elasticities (analysis.sensitivity.local_sensitivity)"):
        from analysis.sensitivity import local_sensitivity

        res = local_sensitivity(ctx.design)
        ctx.cache["local_sensitivity"] = res
        table = _elasticity_table(res)
        fig = F.elasticity_figure(table)
        sec.add_figure(
            "elasticities",
            "Local elasticities of the statics metrics",
            "Red: the metric grows with the parameter; blue: it falls; blank: undefined (the metric is 0 or "
            "infinite here). Read along a row to see which parameters a metric is sensitive to at this "
            "design.",
            fig,
        )
    with sec.attempt("the Sobol indices (analysis.sensitivity.sobol_indices)"):
        from analysis.sensitivity import MetricFunction, metric_names, sobol_indices

        avail = set(metric_names())
        metrics = tuple(m for m in SOBOL_METRICS if m in avail)
        n = 64 if ctx.quick else 256
        res = sobol_indices(MetricFunction(metrics=metrics), n=n, seed=ctx.seed, num_resamples=100)
        ctx.cache["sobol"] = res
        idx = _sobol_table(res)
        fig = F.sobol_figure(idx)
        sec.add_figure(
            "sobol",
            "Sobol indices of the statics metrics",
            f"Saltelli sample of base size {n} ({n * 10} designs) over the Table I box. A tall ST bar marks "
            "a "
            "parameter that matters for that metric somewhere in the box; a gap between ST and S1 means it "
            "acts through interactions. r_I is read as its fraction of the range [4 mm, R_I - delta]. "
            f"Small samples make the indices noisy (bootstrap half-width up to "
            f"{np.nanmax(res.ST_conf):.2f} here).",
            fig,
        )


#: The statics metrics whose Sobol indices the report shows: grasp force, ejection, mode switching.
SOBOL_METRICS: tuple[str, ...] = (
    "grasp_force_min",
    "grasp_force_flatness",
    "ejection_free_fraction",
    "switch_margin",
    "draw_in_band_width",
    "aperture_rest",
)


def _elasticity_table(res: Any) -> dict[str, dict[str, float]]:
    df = res.to_dataframe()
    return {str(m): {str(k): float(v) for k, v in row.items()} for m, row in df.iterrows()}


def _sobol_table(res: Any) -> dict[str, dict[str, tuple[float, ...]]]:
    out: dict[str, dict[str, tuple[float, ...]]] = {}
    for k, o in enumerate(res.outputs):
        out[str(o)] = {
            str(p): (
                float(res.S1[k, j]),
                float(res.ST[k, j]),
                float(res.S1_conf[k, j]),
                float(res.ST_conf[k, j]),
            )
            for j, p in enumerate(res.parameters)
        }
    return out


# --------------------------------------------------------------------------------------
# 8. simulated trials


def _filmstrip_task(design: GripperDesign, obj: str, seed: int) -> dict[str, Any]:
    """Run one traced trial and render its filmstrip; picklable for process pools."""
    import os
    import tempfile

    from planar_sim import run_trial

    from .document import FIGURE_DPI

    r = run_trial(design, obj, seed=seed, trace=True)
    fd, tmp = tempfile.mkstemp(suffix=".png")
    os.close(fd)
    try:
        # At the PDF's text width, so its 10.5 pt labels print at 10.5 pt; the report gives the title.
        r.filmstrip(tmp, n_frames=6, width=6.7, fontsize=10.5, title=False, dpi=FIGURE_DPI)
        with open(tmp, "rb") as fh:
            png = fh.read()
    finally:
        os.unlink(tmp)
    return {
        "png": png,
        "seed": int(seed),
        "lift_height": float(r.lift_height),
        "outcome": str(r.outcome),
        "dt": getattr(r, "dt", None),
        "contacts": list(getattr(r, "contacts", []) or []),
        "mode_times": dict(getattr(r, "mode_times", {}) or {}),
        "ended_by": str(getattr(r, "ended_by", "")),
        "mp_max": max(r.joint_extremes["theta_M1"][1], r.joint_extremes["theta_M2"][1]),
        "ip_max": max(r.joint_extremes["theta_I1"][1], r.joint_extremes["theta_I2"][1]),
    }


def build_trials(ctx: ReportContext, sec: Section) -> None:
    """Filmstrips, per-object lift heights over seeds and the score."""
    d = ctx.design
    sec.paragraphs.append(
        f"The paper's protocol in the planar simulator, {plural(ctx.trials, 'trial')} per object: the hand "
        "closes on "
        "the object lying on the ground while the palm rises to keep the fingertips at their height, then "
        "lifts at constant speed under a random disturbance that grows with the lift height h. A trial "
        "scores the height reached while the object was still held; the design's score is the paper's "
        "eq. 11, prod_i (1 + mean_j h_ij)."
    )
    sec.paragraphs.append(
        f"Simulator of crawlergrip 0.2: the fingers have the mechanism's joint ranges (MP flexion "
        f"0-{np.degrees(d.theta_M_max):.0f} deg, IP up to {np.degrees(d.theta_I_max):.0f} deg), the "
        "proximal phalanges collide with the palm, and the solver runs a 0.5 ms loop with 0.25 ms "
        "Pymunk steps; at these settings the ranking of designs (rank correlation 0.97) and how trials "
        "end (93%) agree with a four times finer reference, the per-object mean lifts for 72% of the "
        "pairs, the default scoring good designs about 15% lower (bench/results/convergence.md). "
        "Scores and lift heights of earlier versions, whose fingers "
        "could fold through the palm, are not comparable with these (docs/simulation.md)."
    )
    with sec.attempt("the score (analysis.scoring.score_design)"):
        from analysis.scoring import score_design

        score = score_design(d, trials=ctx.trials, seed=ctx.seed, executor=ctx.executor)
        ctx.cache["score"] = score
        rows = []
        for o in score.objects:
            h = np.asarray(o.lift_heights, dtype=float)
            h = h[np.isfinite(h)]
            stats = [f"{1e3 * float(f(h)):.0f}" if h.size else "-" for f in (np.mean, np.min, np.max)]
            rows.append([o.object, *stats, counts_text(outcome_counts(o.outcomes)), str(o.seeds[0])])
        sec.add_table(
            "lift",
            f"Lift heights over {plural(ctx.trials, 'seed')} per object (mm), and how the trials ended. "
            f"'seed of trial 1': the simulation seed derived from base seed {score.seed} "
            "(analysis.scoring.trial_seeds); "
            f"'crawlergrip simulate --design {_design_arg(ctx)} --object OBJECT --seed N' "
            "reruns that trial.",
            ["object", "mean h (mm)", "min h (mm)", "max h (mm)", "outcomes", "seed of trial 1"],
            rows,
        )
        kinds = (
            score.score_valid_trials
            if not score.valid
            else {"score": score.score, "mean": score.mean, "minimum": score.minimum}
        )
        sec.add_table(
            "score",
            "The design's score over the seven objects (paper eq. 11 and alternatives).",
            ["quantity", "value"],
            [
                ["score prod(1 + mean h), h in m", _fmt(kinds["score"], 4)],
                ["mean lift height (mm)", f"{1e3 * kinds['mean']:.0f}"],
                ["minimum object mean (mm)", f"{1e3 * kinds['minimum']:.0f}"],
                ["invalid trials", str(score.n_invalid)],
                ["base seed", str(score.seed)],
                ["wall time (s)", _fmt(score.wall_time, 3)],
            ],
        )
        if not score.valid:
            sec.note(
                f"{plural(score.n_invalid, 'trial was', 'trials were')} invalid (the simulation became "
                "unphysical); the score above uses the valid trials only and the design's official score is "
                "undefined."
            )
        fig = F.lift_heights_figure(
            {o.object: o.lift_heights for o in score.objects},
            {o.object: o.outcomes for o in score.objects},
            cap=(score.protocol or {}).get("lift_cap"),
        )
        sec.add_figure(
            "lift-heights",
            "Lift height per object over seeds",
            f"Each dot is one seed's trial, coloured by how it ended; the bar is the mean that enters the "
            f"score (lift cap {1e3 * (score.protocol or {}).get('lift_cap', float('nan')):g} mm). "
            "Lift heights are chaotic in the seed (the spread between dots), so judge a design on the "
            "distribution, not one trial.",
            fig,
        )
        for k, v in (score.versions or {}).items():
            if k in ("crawlergrip", "pymunk", "numpy"):
                ctx.facts[f"{k} version"] = str(v)
    with sec.attempt("the filmstrips (planar_sim.run_trial(...).filmstrip)"):
        from analysis.scoring import trial_seeds
        from planar_sim.result import stop_reason

        objs = [o.object for o in score.objects] if "score" in ctx.cache else None
        if objs is None:
            from planar_sim import PAPER_OBJECTS

            objs = list(PAPER_OBJECTS)
        seeds = [trial_seeds(ctx.seed, i, 0)[0] for i in range(len(objs))]
        if ctx.executor is not None:
            futs = [ctx.executor.submit(_filmstrip_task, d, o, s) for o, s in zip(objs, seeds, strict=True)]
            results = [f.result() for f in futs]
        else:
            results = [_filmstrip_task(d, o, s) for o, s in zip(objs, seeds, strict=True)]
        strips = {}
        for o, s, r in zip(objs, seeds, results, strict=True):
            strips[o] = {**r, "seed": s}
        ctx.cache["strips"] = strips
        findings = _findings(ctx)
        verdicts = {v.object: v for v in findings.verdicts} if findings else {}
        for n in findings.notes if findings else []:
            sec.note(n)
        for o, s, r in zip(objs, seeds, results, strict=True):
            if r.get("dt"):
                ctx.facts["simulation time step"] = f"{1e3 * float(r['dt']):g} ms"
            mt = r.get("mode_times", {})
            modes = (
                ", ".join(f"mode {m} at {mt[m]:.2f} s" for m in ("b", "c") if m in mt)
                or "the slider never left mode (a)"
            )
            touch = " ".join(r.get("contacts", [])) or "nothing"
            ranges = ""
            if r.get("mp_max") is not None:
                ranges = (
                    f" Largest flexion reached: MP {np.degrees(r['mp_max']):.0f} deg (range "
                    f"{np.degrees(d.theta_M_max):.0f} deg), IP {np.degrees(r['ip_max']):.0f} deg (range "
                    f"{np.degrees(d.theta_I_max):.0f} deg)."
                )
            v = verdicts.get(o)
            verdict = (
                f" Verdict over {plural(ctx.trials, 'trial')}: {v.status}, {v.ended}. {v.why}" if v else ""
            )
            sec.add_figure(
                f"filmstrip-{_slug(o)}",
                f"Trial 1 of {o}: {r['outcome']}, lift {1e3 * r['lift_height']:.0f} mm",
                f"Rerun it with: {simulate_command(_design_arg(ctx), o, s)}. Frames left to right, top to "
                "bottom in time. Each panel has a height scale in mm above the ground on its left (the view "
                "follows the palm up); lift panels give how far the object has risen since the lift "
                "started, and the last panel is the last frame before the trial stopped. "
                f"Outcome: {r['outcome']}, lift "
                f"{1e3 * r['lift_height']:.0f} mm; the trial stopped because "
                f"{stop_reason(r.get('ended_by', ''))}; {modes}; touching the object at lift start: "
                f"{touch}." + ranges + verdict,
                r["png"],
                wide=True,
            )


def _design_arg(ctx: ReportContext) -> str:
    """What ``crawlergrip simulate --design`` takes for the reported design."""
    return "paper" if ctx.design == GripperDesign.paper_optimum() else "DESIGN_FILE"


def _findings(ctx: ReportContext) -> Any:
    """The report's :class:`~analysis.report.findings.Findings`, built once from the cached results."""
    if "findings" in ctx.cache:
        return ctx.cache["findings"]
    score = ctx.cache.get("score")
    if score is None:
        return None
    alt = ctx.cache.get("box_reach_alt") or (None, "")
    f = build_findings(
        ctx.design,
        score,
        strips=ctx.cache.get("strips"),
        reach=ctx.cache.get("box_reach"),
        reach_alt=alt[0],
        alt_label=alt[1],
        state_map=ctx.cache.get("grasp_state_map"),
        grasp=ctx.cache.get("parallel_grasp"),
        design_arg=_design_arg(ctx),
    )
    ctx.cache["findings"] = f
    return f


def _slug(s: str) -> str:
    return "".join(c if c.isalnum() else "-" for c in s).strip("-")


# --------------------------------------------------------------------------------------
# 9. study


def build_study(ctx: ReportContext, sec: Section) -> None:
    """Optimization history and parameter importances of an Optuna study."""
    if not ctx.study:
        sec.status = "skipped"
        sec.note("No study was given (use --study NAME --storage URL to include an optimization record).")
        return
    sec.paragraphs.append(
        f"The record of Optuna study '{ctx.study}' ({_redact(ctx.storage)}): every trial's score and "
        "per-object lift heights, the importance of each parameter for the score, and rank correlations of "
        "the score with parameters and ratios (the paper's future work: a statistical reading of the "
        "optimization record)."
    )
    with sec.attempt("the study record (analysis.study.StudyRecord)"):
        from analysis.study import StudyRecord

        rec = StudyRecord.load(ctx.study, ctx.storage, importance="fanova", n_boot=300, seed=ctx.seed)
        best = rec.best
        if best is not None:
            ctx.cache["study_best"] = float(best["value"])
        cfg = rec.config or {}
        rows = [
            ["trials", str(len(rec.rows))],
            ["complete", str(rec.n_complete)],
            ["pruned (failed the quasi-static rules, or a simulation was invalid)", str(rec.n_pruned)],
            ["failed", str(rec.n_failed)],
            ["sampler, seed", f"{cfg.get('sampler', '?')}, {cfg.get('seed', '?')}"],
            ["objective", str(cfg.get("objective", "?"))],
            ["trials per object", str(cfg.get("trials_per_object", "?"))],
            ["best score", _fmt(best["value"], 4) if best else "-"],
            ["best trial", str(best["number"]) if best else "-"],
        ]
        sec.add_table("study", "The study.", ["quantity", "value"], rows)
        bp = rec.best_params_mm()
        if bp:
            mm = ctx.design.to_mm()
            prow = [[n, _fmt(float(bp[n]), 4), _fmt(float(mm[n]), 4)] for n in OPTIMIZED if n in bp]
            sec.add_table(
                "study-best",
                "The study's best design against the reported design (mm, N/mm, N).",
                ["parameter", "study best", "this report's design"],
                prow,
            )
        fig = F.history_figure(rec.history(), rec.objects(), f"study '{ctx.study}'")
        sec.add_figure(
            "history",
            "Optimization history",
            "Top: per-object mean lift height of every complete trial. Bottom: the score (paper eq. 11) of "
            "each trial and the best so far. A best-so-far line still rising at the end means the budget was "
            "too small to converge; objects stuck at 0 are the ones no design lifts yet.",
            fig,
        )
        if rec.importances:
            fig = F.importance_figure(rec.importances)
            sec.add_figure(
                "importances",
                "Parameter importances",
                "Share of the score's variance over the complete trials that each parameter explains "
                f"({rec.importance_method}; r_I appears as r_I_frac, its fraction of [4 mm, R_I - delta]). "
                "The sampler concentrates trials where scores were good, so these describe the sampled "
                "region, not the whole box.",
                fig,
            )
        else:
            sec.note(f"No parameter importances: {rec.importance_note or 'not computed'}.")
        if rec.effects:
            fig = F.effects_figure(rec.effects)
            sec.add_figure(
                "effects",
                "Parameter effects",
                "Spearman rank correlation of the score with each parameter, with ratios of parameters and "
                "with the effective IP moment arm R_I - r_I, with 95 % bootstrap intervals. An interval that "
                "excludes 0 is an effect the record supports.",
                fig,
            )


def _redact(url: str | None) -> str:
    """The storage as the report names it: user and secrets hidden (:func:`analysis.redact.redact_url`)."""
    from analysis.redact import redact_url

    return redact_url(url, hide_user=True) if url else "the default storage"


# --------------------------------------------------------------------------------------
# 0. summary (built last from what the other sections computed, shown first)


def build_summary(ctx: ReportContext, sec: Section) -> None:
    """Key numbers of the design, gathered from the other sections' results."""
    d = ctx.design
    c = ctx.cache
    rows: list[list[str]] = []
    flags: list[str] = []

    def add(what: str, value: str, reference: str = "", ok: bool | None = None) -> None:
        rows.append([what, value, reference])
        flags.append("" if ok is None else ("good" if ok else "bad"))

    viol = DESIGN_SPACE.violations(d)
    add(
        "inside the paper's search box (Table I)",
        "yes" if not viol else f"no ({len(viol)} bounds)",
        "all 8 parameters",
        not viol,
    )
    mc = c.get("mode_curve")
    if mc is not None:
        Tb, Tc = float(mc.T_switch_b), float(mc.T_switch_c)
        add("slider switch a -> b (unloaded crawler)", f"{Tb:.1f} N", "T_pt")
        add(
            "slider switch b -> c (unloaded crawler)",
            f"{_fmt(Tc, 3)} N",
            f"< T_max = {d.T_max:.0f} N",
            bool(np.isfinite(Tc) and Tc < d.T_max),
        )
    fc = c.get("free_closing")
    if fc is not None:
        ap = np.asarray(fc.aperture)
        met = np.flatnonzero(ap <= 1e-6)
        add(
            "rest aperture (DP inner faces)",
            f"{1e3 * float(ap[0]):.0f} mm",
            "> 150 mm (widest object)",
            bool(ap[0] > 0.150),
        )
        add("free closing: fingers meet at", f"{float(fc.T_m[met[0]]):.1f} N" if met.size else "never", "")
        add("palm rise needed to keep the tips clear", f"{1e3 * float(np.max(fc.palm_lift)):.0f} mm", "")
    gf = c.get("grasp_force_objects")
    if gf is not None:
        f = np.asarray(gf[1], dtype=float)
        if np.all(np.isfinite(f)):
            add(
                "parallel grasp force over the objects' widths",
                f"{f.min():.1f}-{f.max():.1f} N",
                "paper prototype: flat, above 20 N",
                bool(f.min() > 20.0),
            )
    gsm = c.get("grasp_state_map")
    found = _findings(ctx)
    if gsm is not None:
        what, ref = (
            found.ejection_row()
            if found is not None
            else (
                "quasi-static PP + DP grasps that hold (ejection map)",
                "straight faces only, not tip pinches",
            )
        )
        add(what, f"{100 * float(np.mean(np.asarray(gsm.state) == 0)):.0f} %", ref)
    sc = c.get("score")
    if sc is not None:
        val = sc.score if sc.valid else sc.score_valid_trials["score"]
        add(
            "score, paper eq. 11: prod(1 + mean h)",
            _fmt(val, 4) + ("" if sc.valid else " (valid trials only)"),
            f"{plural(sc.trials, 'trial')} per object, base seed {sc.seed}",
            sc.valid if not sc.valid else None,
        )
        add("mean / minimum object lift height", f"{1e3 * sc.mean:.0f} mm / {1e3 * sc.minimum:.0f} mm", "")
    if found is not None:
        add(
            "trial outcomes",
            ", ".join(f"{k} {v}" for k, v in sorted(found.counts.items())),
            "power = drawn in to the PP or palm",
        )
        n = len(found.verdicts)
        add(
            "objects held in every trial / lost in every trial",
            f"{len(found.grasped)} of {n} / {len(found.lost)} of {n}",
            ", ".join(v.object for v in found.lost) or "none lost",
            not found.lost,
        )
    best = c.get("study_best")
    if best is not None:
        add("study best value", _fmt(best, 4), f"study '{ctx.study}'")
    sec.paragraphs.append(
        f"Key numbers of design '{ctx.label}', gathered from the sections below. "
        "Green rows meet the reference given, red rows do not."
    )
    sec.add_table("summary", "Summary of the design.", ["quantity", "this design", "reference"], rows, flags)


# --------------------------------------------------------------------------------------
# conclusions (built last, shown first)


def build_conclusions(ctx: ReportContext, sec: Section) -> None:
    """What the design grasps, what it loses, why, and which parameter to move (from the findings)."""
    found = _findings(ctx)
    if found is None:
        sec.status = "degraded"
        sec.note(
            "No conclusions: the simulated trials could not be scored (see section 'Simulated grasp trials')."
        )
        return
    sc = ctx.cache.get("score")
    value = None if sc is None else (sc.score if sc.valid else None)
    sec.paragraphs.extend(conclusions(found, ctx.label, value))
    sec.paragraphs.append(f"Verdict per object over {plural(found.n_trials, 'trial')}:")
    sec.paragraphs.extend(v.line for v in found.verdicts)
    rows = []
    for v in found.verdicts:
        h = np.asarray(v.lift_heights, dtype=float)
        h = h[np.isfinite(h)]
        rows.append([v.object, v.status, counts_text(v.counts), f"{1e3 * h.mean():.0f}" if h.size else "-"])
    flags = {"grasped": "good", "unreliable": "bad", "lost": "bad"}
    sec.add_table(
        "verdicts",
        "The verdicts at a glance: 'grasped' = held in every trial, 'lost' = in none.",
        ["object", "verdict", "outcomes", "mean lift h (mm)"],
        rows,
        [flags[v.status] for v in found.verdicts],
    )
    for n in found.notes:
        sec.note(n)


# --------------------------------------------------------------------------------------

#: (key, title, builder) in display order.
SECTIONS: tuple[tuple[str, str, Callable[[ReportContext, Section], None]], ...] = (
    ("parameters", "Design parameters", build_parameters),
    ("transmission", "Tendon transmission: moment arms", build_transmission),
    ("modes", "Slider modes against motor tension", build_modes),
    ("closing", "Free closing", build_closing),
    ("grasp-force", "Parallel grasp force", build_grasp_force),
    ("friction", "Transmission friction", build_friction),
    ("ejection", "Grasp states, ejection and crawler draw-in", build_ejection),
    ("sensitivity", "Sensitivity of the statics metrics", build_sensitivity),
    ("trials", "Simulated grasp trials and score", build_trials),
    ("study", "Optimization study", build_study),
)


#: The summary section, built after the others (it reads their results) and shown first.
SUMMARY: tuple[str, str, Callable[[ReportContext, Section], None]] = ("summary", "Summary", build_summary)

#: The conclusions, built after the others and shown before the summary.
CONCLUSIONS: tuple[str, str, Callable[[ReportContext, Section], None]] = (
    "conclusions",
    "Conclusions",
    build_conclusions,
)


Builder = Callable[[ReportContext, Section], None]


def _run(ctx: ReportContext, key: str, title: str, builder: Builder) -> Section:
    sec = Section(key=key, title=title)
    if ctx.on_section is not None:
        ctx.on_section(title)
    t0 = time.perf_counter()
    with sec.attempt(f"section '{title}'"), warnings.catch_warnings():
        # Metrics that are undefined somewhere (0/0, inf - inf) are shown as blanks; their numpy
        # warnings would only clutter the command line.
        warnings.simplefilter("ignore", RuntimeWarning)
        builder(ctx, sec)
    sec.seconds = time.perf_counter() - t0
    return sec


def build_sections(ctx: ReportContext) -> list[Section]:
    """Run every builder (conclusions and summary shown first); a builder that raises leaves a note."""
    out = [_run(ctx, key, title, builder) for key, title, builder in SECTIONS]
    return [_run(ctx, *CONCLUSIONS), _run(ctx, *SUMMARY), *out]
