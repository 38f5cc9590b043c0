"""The report section of simulated grasp trials: filmstrips, outcomes and the score."""

from __future__ import annotations

from typing import Any

import numpy as np

from planar_sim.protocol import TrialProtocol
from tendon_model.design import GripperDesign

from ... import plotting as F
from ..document import Section
from ..findings import counts_text, outcome_counts, plural, simulate_command
from ._context import ReportContext, _design_arg, _findings, _fmt, _slug


def _filmstrip_task(design: GripperDesign, obj: str, seed: int, engine: Any = None) -> dict[str, Any]:
    """Run one traced trial and render its filmstrip; picklable for process pools."""
    import os
    import tempfile

    from planar_sim import run_trial

    from ..document import FIGURE_DPI

    r = run_trial(design, obj, seed=seed, trace=True, engine=engine)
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
        f"Simulator of crawlergrip 0.3: the fingers have the mechanism's joint ranges (MP flexion "
        f"0-{np.degrees(d.theta_M_max):.0f} deg, IP up to {np.degrees(d.theta_I_max):.0f} deg), the "
        "proximal phalanges collide with the palm, and the solver runs a 0.5 ms loop with 0.25 ms "
        f"Pymunk steps and {TrialProtocol().iterations} iterations; at these settings the ranking of "
        "designs (rank correlation 0.92) and how trials end (96%) agree with a four times finer "
        "reference, the per-object mean lifts for 79% of the pairs (the same settings agree with "
        "themselves over other seeds for 74%), and the scores of a study's best designs are unbiased "
        "(median ratio 0.99; bench/results/convergence.md). Scores and lift heights of earlier "
        "versions are not comparable with these: in 0.1 the fingers could fold through the palm, and "
        "0.2's 10 solver iterations scored a study's best designs 1.5-1.9 times their reference "
        "(docs/simulation.md)."
    )
    with sec.attempt("the score (analysis.scoring.score_design)"):
        from analysis.scoring import score_design

        score = score_design(d, trials=ctx.trials, seed=ctx.seed, executor=ctx.executor, engine=ctx.engine)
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
            if k in ("crawlergrip", "pymunk", "numpy", "mujoco"):
                ctx.facts[f"{k} version"] = str(v)
    if "score" in ctx.cache and ctx.engine is not None:
        with sec.attempt("the two-engine table (analysis.scoring.score_design in both engines)"):
            _two_engine_table(ctx, sec, ctx.cache["score"])
    with sec.attempt("the filmstrips (planar_sim.run_trial(...).filmstrip)"):
        from analysis.scoring import trial_seeds
        from planar_sim.result import stop_reason

        objs = [o.object for o in score.objects] if "score" in ctx.cache else None
        # The engine is passed on only when it is not the default (Pymunk).
        eng = () if ctx.engine is None or ctx.engine.name == "pymunk" else (ctx.engine,)
        if objs is None:
            from planar_sim import PAPER_OBJECTS

            objs = list(PAPER_OBJECTS)
        seeds = [trial_seeds(ctx.seed, i, 0)[0] for i in range(len(objs))]
        if ctx.executor is not None:
            futs = [
                ctx.executor.submit(_filmstrip_task, d, o, s, *eng) for o, s in zip(objs, seeds, strict=True)
            ]
            results = [f.result() for f in futs]
        else:
            results = [_filmstrip_task(d, o, s, *eng) for o, s in zip(objs, seeds, strict=True)]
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
                f" Verdict over {plural(ctx.trials, 'trial')}: {v.status}, {v.ended}. {v.why}"
                + (f" To change: {v.change}" if v.change else "")
                if v
                else ""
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


def _two_engine_table(ctx: ReportContext, sec: Section, score: Any) -> None:
    """The same trials in the other engine, per object beside the first: does the verdict hold?"""
    import importlib.util

    from analysis.scoring import score_design

    first = score.engine
    other = "mujoco" if first == "pymunk" else "pymunk"
    if other == "mujoco" and importlib.util.find_spec("mujoco") is None:
        sec.note(
            "The second engine (MuJoCo) is not installed, so the verdicts above come from one contact model "
            "only: pip install 'crawlergrip[mujoco]' adds the side-by-side table (docs/simulation.md, "
            "'Two engines')."
        )
        return
    second = score_design(ctx.design, trials=ctx.trials, seed=ctx.seed, executor=ctx.executor, engine=other)
    ctx.cache["score_" + other] = second
    rows = []
    for a, b in zip(score.objects, second.objects, strict=True):
        ha, hb = a.mean_lift_height, b.mean_lift_height
        agree = sum(x == y for x, y in zip(a.outcomes, b.outcomes, strict=True))
        rows.append(
            [
                a.object,
                f"{1e3 * ha:.0f}" if np.isfinite(ha) else "invalid",
                counts_text(outcome_counts(a.outcomes)),
                f"{1e3 * hb:.0f}" if np.isfinite(hb) else "invalid",
                counts_text(outcome_counts(b.outcomes)),
                f"{agree}/{len(a.outcomes)}",
            ]
        )
    rows.append(["score (eq. 11)", _fmt(score.score, 4), "", _fmt(second.score, 4), "", ""])
    sec.add_table(
        "two-engines",
        f"The same trials (same seeds, so the same disturbance draws) in both engines: {first} "
        f"(the rest of this report) and {other}. The two differ only in the contact model and its solver; "
        "where their mean lifts or outcomes differ, the verdict depends on the contact model "
        "(docs/simulation.md, 'Two engines'). Same outcome: trials of the same seed that ended the same way.",
        [
            "object",
            f"mean h {first} (mm)",
            "outcomes",
            f"mean h {other} (mm)",
            "outcomes",
            "same outcome",
        ],
        rows,
    )
