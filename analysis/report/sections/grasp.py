"""Report sections on grasp states, ejection, crawler draw-in and the sensitivity of the statics metrics."""

from __future__ import annotations

from typing import Any

import numpy as np

from tendon_model.design import DESIGN_SPACE

from ... import plotting as F
from ..document import Section
from ._context import ReportContext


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
