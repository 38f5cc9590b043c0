"""Summarize a stored study into ``studies/<name>_summary.json`` and ``.md`` (no database in the repo).

Usage::

    python studies/summarize.py --study NAME --storage URL [--out-dir studies] [--plot-dir DIR]

The summary holds the trial counts, the best design against the paper's
Table I, whether R_M and l_M go to their upper bounds and R_I to its lower
bound, the effective IP moment arm ``R_I*sqrt(1+sin theta_I) - r_I``, the
parameter importances (fANOVA) and the rank correlations of the score with
each parameter and ratio (bootstrap intervals), plus the study's
configuration and versions.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from analysis.study_record import StudyRecord, paper_comparison


def _f(v, fmt=".3g") -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, fmt)


def summarize(study: str, storage: str, out_dir: Path, plot_dir: Path | None = None) -> tuple[Path, Path]:
    """Write the JSON and markdown summaries; returns their paths."""
    rec = StudyRecord.load(study, storage)
    d = rec.to_dict()
    best = rec.best_design()
    d["paper_comparison"] = paper_comparison(best) if best is not None else None
    first_best = None
    if rec.best is not None:
        first_best = rec.best["number"]
    d["best_reached_at_trial"] = first_best
    d["wall_time_s"] = {
        "sum_of_trial_wall_times": sum(r["wall_time_s"] for r in rec.rows if math.isfinite(r["wall_time_s"]))
    }
    starts = sorted(r["datetime_start"] for r in rec.rows if r["datetime_start"])
    d["first_trial_start"], d["last_trial_start"] = (starts[0], starts[-1]) if starts else (None, None)
    if plot_dir is not None:
        d["plots"] = [str(p) for p in rec.plot(plot_dir)]
    out_dir.mkdir(parents=True, exist_ok=True)
    jp = out_dir / f"{study}_summary.json"
    jp.write_text(json.dumps(d, indent=2) + "\n")

    cfg = d["config"]
    lines = [
        f"# Study `{study}`",
        "",
        f"Trials: {d['n_trials']} ({d['n_complete']} complete, {d['n_pruned']} pruned "
        f"{d['pruned_reasons']}, {d['n_failed']} failed, {d['n_running']} running). "
        f"Objective: {cfg.get('objective')}, objects {cfg.get('objects') or 'paper seven'}, "
        f"{cfg.get('trials_per_object')} trials per object, sampler {cfg.get('sampler')}, "
        f"seed {cfg.get('seed')}. Trials started {d['first_trial_start']} .. {d['last_trial_start']}.",
        "",
    ]
    if best is not None:
        pc = d["paper_comparison"]
        lines += [
            f"Best score {_f(d['best_value'], '.4g')} at trial {d['best_trial']} "
            "(paper: best at trial 976 of 2000; scores are not comparable across simulators).",
            "",
            "| parameter | this study | paper (Table I) | lower | upper | unit |",
            "|---|---|---|---|---|---|",
        ]
        for r in pc["table"]:
            lines.append(
                f"| {r['parameter']} | {_f(r['design'])} | {_f(r['paper'])} | "
                f"{_f(r['lower'])} | {_f(r['upper'])} | {r['unit']} |"
            )
        f = pc["findings"]
        arm = f["effective_IP_arm_mm"]
        lo_arm, hi_arm = arm["range_in_box_theta_0"]
        heights = d["best_objects_mean_lift_height_m"] or {}
        lines += [
            "",
            f"Paper's findings, checked on this study's best design ({f['tolerance']}):",
            "",
            f"- R_M at its upper bound: {f['R_M_at_upper_bound']['design']} (paper: yes)",
            f"- l_M at its upper bound: {f['l_M_at_upper_bound']['design']} (paper: yes)",
            f"- R_I at its lower bound: {f['R_I_at_lower_bound']['design']} (paper: yes)",
            f"- effective IP moment arm R_I*sqrt(1+sin theta_I) - r_I: "
            f"{_f(arm['design']['theta_0'])} mm at theta_I = 0, {_f(arm['design']['theta_90deg'])} mm "
            f"at 90 deg (paper: {_f(arm['paper']['theta_0'])} and "
            f"{_f(arm['paper']['theta_90deg'])} mm; "
            f"possible range at theta_I = 0: {lo_arm:.0f}..{hi_arm:.0f} mm)",
            "",
            "Per-object mean lift height of the best design (m): "
            + ", ".join(f"{k} {_f(v)}" for k, v in heights.items()),
            "",
        ]
    if d["importances"]:
        lines += [
            f"Importances ({d['importance_method']}): "
            + ", ".join(f"{k} {v:.3f}" for k, v in d["importances"].items()),
            "",
        ]
    if d["effects"]:
        lines += [
            "Effects on the score over the complete trials (Spearman rho, 95% bootstrap interval; "
            "TPE samples good regions more, so these describe the sampled region):",
            "",
            "| feature | rho | interval | meaning |",
            "|---|---|---|---|",
        ]
        for e in d["effects"]:
            lines.append(
                f"| {e['feature']} | {_f(e['rho'], '+.2f')} | [{_f(e['ci_low'], '+.2f')}, "
                f"{_f(e['ci_high'], '+.2f')}] | {e['description']} |"
            )
    mp = out_dir / f"{study}_summary.md"
    mp.write_text("\n".join(lines) + "\n")
    return jp, mp


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", required=True)
    ap.add_argument("--storage", required=True)
    ap.add_argument("--out-dir", default=str(Path(__file__).parent))
    ap.add_argument("--plot-dir", default=None)
    a = ap.parse_args()
    for p in summarize(a.study, a.storage, Path(a.out_dir), Path(a.plot_dir) if a.plot_dir else None):
        print(f"wrote {p}")


if __name__ == "__main__":
    main()
