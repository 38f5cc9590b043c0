"""Report sections built from the others or from a study: the optimization study, summary and conclusions."""

from __future__ import annotations

import numpy as np

from tendon_model.design import DESIGN_SPACE, OPTIMIZED

from ... import plotting as F
from ..document import Section
from ..findings import CONCLUSION_COLUMNS, conclusions, conclusions_table, plural
from ._context import ReportContext, _findings, _fmt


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
            ["goals", ", ".join(rec.objectives)],
            ["pruner", (cfg.get("pruner") or {}).get("name", "none")],
            ["searched fields", ", ".join(rec.searched)],
        ]
        fixed = (cfg.get("search_space") or {}).get("fixed") or {}
        if fixed:
            rows.append(
                ["fixed by the space (mm convention)", ", ".join(f"{k} = {v:g}" for k, v in fixed.items())]
            )
        sec.add_table("study", "The study.", ["quantity", "value"], rows)
        bp = rec.best_params_mm()
        if bp:
            mm = ctx.design.to_mm()
            bounds = (cfg.get("search_space") or {}).get("search") or {}

            def bound(n: str, k: str) -> str:
                return _fmt(float(bounds[n][k]), 4) if n in bounds else "-"

            names = [*OPTIMIZED, *(n for n in rec.searched if n not in OPTIMIZED)]
            prow = [
                [n, _fmt(float(bp[n]), 4), _fmt(float(mm[n]), 4), bound(n, "low"), bound(n, "high")]
                for n in names
                if bp.get(n) is not None
            ]
            sec.add_table(
                "study-best",
                "The study's best design against the reported design, with the study's own search bounds "
                "(mm convention: mm, N/mm, N; '-' where the study does not search the field).",
                ["parameter", "study best", "this report's design", "study lower", "study upper"],
                prow,
            )
        if len(rec.objectives) > 1:
            sec.add_figure(
                "pareto",
                "Pareto front",
                f"Every complete trial by the study's goals ({', '.join(rec.objectives[:2])}, both "
                "maximized); the front joined and labelled with trial numbers (report one with "
                "--design trial:N).",
                rec.pareto_figure(),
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


# conclusions (built last, shown first)


def build_conclusions(ctx: ReportContext, sec: Section) -> None:
    """The overall verdict in at most three sentences, then one row per object (from the findings).

    The row gives the object's verdict, mean lift, outcome counts and what to change; why it
    ended so, and the command that reruns it, are in its filmstrip caption (section 'Simulated
    grasp trials').
    """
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
    rows, flags = conclusions_table(found)
    sec.add_table(
        "verdicts",
        f"The verdict per object over {plural(found.n_trials, 'trial')}: 'grasped' = held in every trial, "
        "'lost' = in none; mean lift over the valid trials; what to change from the statics where they "
        "decide it (why each object ended so, and how to rerun it: its filmstrip caption).",
        list(CONCLUSION_COLUMNS),
        rows,
        flags,
    )
    for n in found.notes:
        sec.note(n)
