"""Summarize a stored study into ``studies/<name>_summary.json`` and ``.md`` (no database in the repo).

Usage::

    python studies/summarize.py --study NAME --storage URL [--out-dir studies] [--plot-dir DIR]
                                [--workers W] [--no-rescore]

The summary holds the trial counts, the re-scoring of the study's 10 best
designs at reference settings (``analysis.study.rescore``: the recorded protocol's
``reference()``, 16 trials per object; cached in the study) with the best
design and the robust best design at those settings and their per-object
outcomes, the best design against the paper's Table I, whether R_M and l_M
go to their upper bounds and R_I to its lower bound, the effective IP moment
arm ``R_I*sqrt(1+sin theta_I) - r_I``, the parameter importances (fANOVA) and
the rank correlations of the score with each parameter and ratio (bootstrap
intervals), plus the study's configuration and versions. File storages and
plot paths are written relative to the working directory, so no machine path
ends up in the repository.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path

from analysis._util import redact_url
from analysis.study import StudyRecord, merge_rescore, open_study, paper_comparison, rescore_study
from tendon_model.design import GripperDesign


def _f(v, fmt=".3g") -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, fmt)


def _relative(path: str | Path) -> str:
    p = str(path)
    return os.path.relpath(p) if os.path.isabs(p) else p


def relative_storage(storage: str) -> str:
    """The storage text with a file path made relative to the working directory (password redacted).

    ``sqlite:///PATH`` and ``journal:PATH`` get a relative ``PATH``; database URLs
    (``postgresql://...``) are only redacted.
    """
    for prefix in ("sqlite:///", "journal:"):
        if storage.startswith(prefix):
            return prefix + _relative(storage[len(prefix) :])
    return redact_url(storage)


def _design(mm: dict | None, cfg: dict) -> GripperDesign | None:
    """A design of the study (mm) on its base design and fixed fields (older studies: the paper's)."""
    if mm is None:
        return None
    base = cfg.get("base_design_mm") or {}
    fixed = (cfg.get("search_space") or {}).get("fixed") or {}
    return GripperDesign.from_mm(**{**base, **fixed, **(cfg.get("constants_mm") or {}), **mm})


def _space_line(cfg: dict) -> str:
    """The study's search space in one line (mm convention)."""
    from analysis.study._searchspace import field_unit

    sp = cfg.get("search_space")
    if not sp:
        return "Search space: Table I (recorded before search spaces were files)."
    items = [
        f"{k} {e['low']:g}..{e['high']:g} {field_unit(k)}" + (" (log)" if e.get("scale") == "log" else "")
        for k, e in sp["search"].items()
    ]
    fixed = [f"{k} = {v:g} {field_unit(k)}" for k, v in (sp.get("fixed") or {}).items()]
    pr = cfg.get("pruner")
    return (
        "Search space: "
        + ", ".join(items)
        + (f"; fixed {', '.join(fixed)}" if fixed else "")
        + f". Goals: {', '.join(cfg.get('objectives') or ['score'])}; pruner "
        + (
            f"{pr['name']} (min_resource {pr['min_resource']}, reduction_factor {pr['reduction_factor']})"
            if pr
            else "none"
        )
        + "."
    )


def _outcome_text(counts: dict) -> str:
    return ", ".join(f"{k} {n}" for k, n in counts.items() if n) or "-"


def _rescore_lines(d: dict) -> list[str]:
    r = d["rescore"]
    if r["status"] != "done":
        return [f"Re-scoring at reference settings: {r.get('note')}.", ""]
    st = r["settings"]
    lines = [
        "## Re-scoring at reference settings",
        "",
        f"The {r['n_designs']} best complete trials (by the study's score) scored again at the study "
        f"protocol's reference settings (dt {1e3 * st['dt']:g} ms, {st['iterations']} solver iterations), "
        f"{st['trials_per_object']} trials per object, seed {st['seed']}"
        + (", under the study's randomization" if st["randomization"] else "")
        + ". Scores are eq. 11 (dimensionless); the worst object is the smallest per-object mean "
        "lift height at reference settings.",
        "",
        "The study's own score of a design is the best of many noisy 4-trial means and so biased "
        "upwards by the selection; the column 'study settings, re-scoring seeds' scores the design "
        f"again at the study's settings with the re-scoring's {st['trials_per_object']} trials per "
        f"object and seed {st['seed']}, so that its ratio to the reference is the solver's part alone.",
        "",
        "| rank | trial | score (study) | score (study settings, re-scoring seeds) | score (reference) "
        "| reference / study | reference / study settings | worst object (mm) | invalid |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in r["table"]:
        m = row["reference_minimum_m"]
        lines.append(
            f"| {row['rank']} | {row['trial']} | {_f(row['default_score'], '.4g')} | "
            f"{_f(row.get('study_settings_score'), '.4g')} | "
            f"{_f(row['reference_score'], '.4g')} | {_f(row['ratio'], '.3f')} | "
            f"{_f(row.get('reference_over_study_settings'), '.3f')} | "
            f"{_f(None if m is None else 1e3 * m, '.0f')} | {row['n_invalid']} |"
        )
    if st.get("engines"):
        lines += _engine_rescore_lines(r, st["engines"])
    best, rb = r["best"], r["robust_best"]
    lines.append("")
    if best is not None:
        lines.append(
            f"Best at reference settings: trial {best['trial']} (rank {best['rank']} by the study's "
            f"score), score {_f(best['value'], '.4g')}."
        )
    if rb is not None:
        lines.append(
            f"Robust best ({r['robust_statistic']['description']}): trial {rb['trial']} "
            f"(rank {rb['rank']}), {_f(rb['value'], '.4g')}."
        )
    lines += ["", "Per-object outcomes at reference settings:", ""]
    lines += [
        "| object | best: mean lift (m) | best: outcomes | robust best: mean lift (m) | "
        "robust best: outcomes |",
        "|---|---|---|---|---|",
    ]
    bo, ro = r["best_outcomes"] or {}, r["robust_best_outcomes"] or {}
    bh, rh = r["best_objects_mean_lift_height_m"] or {}, r["robust_best_objects_mean_lift_height_m"] or {}
    for o in bo:
        lines.append(
            f"| {o} | {_f(bh.get(o))} | {_outcome_text(bo[o])} | {_f(rh.get(o))} | "
            f"{_outcome_text(ro.get(o, {}))} |"
        )
    return [*lines, ""]


def _engine_rescore_lines(r: dict, engines: list[str]) -> list[str]:
    """Per re-scored design its reference score in each engine and the ratio to the paper design's."""
    head = " | ".join(f"{e} (reference) | {e} / paper" for e in engines)
    lines = [
        "",
        f"Re-scored in {len(engines)} engines, each at its own reference settings (Pymunk: dt / 4 and 5x the "
        "iterations; MuJoCo: `MujocoSettings().reference()`), with the paper design; a design's reference "
        "score above is the smallest of its ratios to the paper design over the engines.",
        "",
        f"| rank | trial | {head} | smallest ratio |",
        "|---|---|" + "---|---|" * len(engines) + "---|",
    ]
    paper = {}
    for row in r["table"]:
        per = row.get("engines") or {}
        cells = " | ".join(
            f"{_f((per.get(e) or {}).get('score'), '.4g')} | {_f((per.get(e) or {}).get('ratio'), '.3f')}"
            for e in engines
        )
        paper = {e: (per.get(e) or {}).get("paper") for e in engines}
        lines.append(f"| {row['rank']} | {row['trial']} | {cells} | {_f(row['reference_score'], '.3f')} |")
    lines.append("")
    lines.append(
        "The paper design at the same settings: "
        + ", ".join(f"{e} {_f(v, '.4g')}" for e, v in paper.items())
        + "."
    )
    best = r.get("best")
    if best is not None:
        row = next(x for x in r["table"] if x["trial"] == best["trial"])
        per = row.get("engines") or {}
        lines += [
            "",
            f"Trial {best['trial']} per object in each engine at its reference settings "
            "(mean lift m; outcomes):",
            "",
            "| object | " + " | ".join(f"{e}: mean lift | {e}: outcomes" for e in engines) + " |",
            "|---|" + "---|---|" * len(engines),
        ]
        objs = [o["object"] for o in (per.get(engines[0]) or {}).get("objects", [])]
        for i, name in enumerate(objs):
            cells = []
            for e in engines:
                o = (per.get(e) or {}).get("objects", [])[i]
                outs: dict = {}
                for oc in o["outcomes"]:
                    outs[oc] = outs.get(oc, 0) + 1
                cells.append(f"{_f(o['mean_lift_height'])} | {_outcome_text(outs)}")
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines


def same_seed_scores(d: dict, workers: int | None = None) -> None:
    """Score each re-scored design again at the *study's* settings with the re-scoring's trials and seed.

    The study's own value of a design is a mean over 4 trials per object at the study's
    seed, and the best of 2000 such noisy values is biased upwards by the selection. Scored
    with the re-scoring's 16 trials and seed, the study-settings score and the reference score
    differ only by the solver settings. Adds ``study_settings_score`` and
    ``reference_over_study_settings`` to every row of ``d["rescore"]["table"]`` (in place).
    """
    r = d.get("rescore") or {}
    if r.get("status") != "done" or r["settings"].get("randomization"):
        return
    from concurrent.futures import ProcessPoolExecutor

    from analysis import score_design
    from planar_sim.protocol import TrialProtocol

    cfg = d["config"]
    protocol = TrialProtocol.from_dict(dict(cfg["protocol"]))
    st = r["settings"]
    with ProcessPoolExecutor(workers or 2) as pool:
        for row in r["table"]:
            s = score_design(
                _design(row["design_mm"], cfg),
                st["objects"],
                trials=st["trials_per_object"],
                seed=st["seed"],
                protocol=protocol,
                executor=pool,
            )
            row["study_settings_score"] = s.score if s.valid else None
            ref = row["reference_score"]
            ok = s.valid and ref is not None and s.score > 0
            row["reference_over_study_settings"] = ref / s.score if ok else None
    r["units"] = {
        **(r.get("units") or {}),
        "study_settings_score": "1 (eq. 11 at the study's settings, with the re-scoring's trials and seed)",
    }


def summarize(
    study: str,
    storage: str,
    out_dir: Path,
    plot_dir: Path | None = None,
    *,
    rescore_designs: bool = True,
    workers: int | None = None,
) -> tuple[Path, Path]:
    """Write the JSON and markdown summaries; returns their paths.

    Parameters
    ----------
    study, storage : str
        The study and its storage.
    out_dir : Path
        Where ``<study>_summary.json`` and ``.md`` go.
    plot_dir : Path, optional
        Also write the history, importance and effect figures there.
    rescore_designs : bool
        Re-score the best designs at reference settings (:func:`analysis.study.rescore_study`;
        cached in the study).
    workers : int, optional
        Processes for the re-scoring (default :data:`analysis.study.rescore.RESCORE_WORKERS`).
    """
    st = open_study(study, storage, create=False, heartbeat_interval=None)
    res = rescore_study(st, workers=workers) if rescore_designs else None
    rec = StudyRecord.from_study(st, storage=storage)
    d = merge_rescore(rec.to_dict(), res, None if rescore_designs else "skipped (--no-rescore)")
    if rescore_designs and not (res is not None and res.settings is not None and res.settings.engines):
        # (over several engines the same-seed check would need each engine's default run; the
        # per-engine table of the re-scoring stands in for it)
        same_seed_scores(d, workers)
    d["storage"] = relative_storage(storage)
    best = _design(d["best_params"], d["config"])
    d["paper_comparison"] = paper_comparison(best) if best is not None else None
    d["paper_comparison_of"] = "best_params" if best is not None else None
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
        plots = []
        for p in rec.plot(plot_dir):  # history.png, ... -> study_<name>_history.png
            p = Path(p)
            named = p.with_name(f"study_{study}_{p.name}")
            p.replace(named)
            plots.append(_relative(named))
        d["plots"] = plots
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
        f"seed {cfg.get('seed')}"
        + (", robust objective (randomized trials)" if cfg.get("randomization") else "")
        + f". Storage {d['storage']}. Trials started {d['first_trial_start']} .. {d['last_trial_start']}.",
        "",
        f"Best score at the study's settings {_f(d['best_value_default_settings'], '.4g')} at trial "
        f"{d['best_trial_default_settings']} (paper: best at trial 976 of 2000; scores are not comparable "
        "across simulators).",
        "",
        _space_line(cfg),
        "",
        *_rescore_lines(d),
    ]
    if best is not None:
        pc = d["paper_comparison"]
        reference = d["best_params_source"] == "reference"
        cols = [("best (reference)" if reference else "best (study settings)", d["best_params"])]
        if reference:
            cols += [
                ("robust best (reference)", d["robust_best_params"]),
                ("best (study settings)", d["best_params_default_settings"]),
            ]
        head = " | ".join(c for c, _ in cols)
        lines += [
            "Designs against the paper's Table I (mm convention):",
            "",
            f"| parameter | {head} | paper (Table I) | lower | upper | unit |",
            "|---|" + "---|" * len(cols) + "---|---|---|---|",
        ]
        for r in pc["table"]:
            vals = " | ".join(_f((mm or {}).get(r["parameter"])) for _, mm in cols)
            lines.append(
                f"| {r['parameter']} | {vals} | {_f(r['paper'])} | "
                f"{_f(r['lower'])} | {_f(r['upper'])} | {r['unit']} |"
            )
        from analysis.study._searchspace import field_unit

        paper_mm = GripperDesign.paper_optimum().to_mm()
        for k, e in ((cfg.get("search_space") or {}).get("search") or {}).items():
            if k in {r["parameter"] for r in pc["table"]}:
                continue
            vals = " | ".join(_f((mm or {}).get(k)) for _, mm in cols)
            lines.append(
                f"| {k} | {vals} | {_f(paper_mm[k])} (default) | {_f(e['low'])} | {_f(e['high'])} "
                f"| {field_unit(k)} |"
            )
        from tendon_model.statics import precision_band

        bands = []
        for label, mm in [*cols, ("paper", GripperDesign.paper_optimum().to_mm())]:
            dd = _design(mm, cfg) if label != "paper" else GripperDesign.paper_optimum()
            if dd is not None:
                bands.append(f"{label} {float(precision_band(dd, 0.020).band):.1f} N")
        d["precision_band_20mm_N"] = bands
        lines += [
            "",
            "Precision-grasp band at 20 mm (tendon_model.statics.precision_band): " + ", ".join(bands) + ".",
        ]
        f = pc["findings"]
        arm = f["effective_IP_arm_mm"]
        lo_arm, hi_arm = arm["range_in_box_theta_0"]
        heights = d["best_objects_mean_lift_height_m"] or {}
        lines += [
            "",
            f"Paper's findings, checked on this study's {cols[0][0]} design ({f['tolerance']}):",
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
            f"Per-object mean lift height of the {cols[0][0]} design (m): "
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
    budget = cfg.get("n_trials") or 2000
    lines += [
        "",
        "## How it was made",
        "",
        "From the repository's root, with the study's storage above (resume the first command to go on "
        "towards its budget; the second rewrites this file, re-scoring only designs not yet in the "
        "study's cache)"
        + (
            f"; the journal is committed gzipped: `crawlergrip study show --study {study} --storage "
            f"{d['storage']}.gz` reads it as it is, and `gunzip -k {d['storage'].split(':', 1)[1]}.gz` "
            "unpacks it for the commands below"
            if str(d.get("storage", "")).startswith("journal:")
            else ""
        )
        + ":",
        "",
        f"    crawlergrip optimize --study {study} --storage {d['storage']} --trials {budget} --workers 2 "
        "--enqueue-paper"
        + (" --space SPACE.toml" if cfg.get("search_space") and cfg["search_space"] != _table1() else "")
        + (f" --pruner {cfg['pruner']['name']}" if cfg.get("pruner") else "")
        + (f" --engines {','.join(e['engine'] for e in cfg['engines'])}" if cfg.get("engines") else ""),
        f"    python studies/summarize.py --study {study} --storage {d['storage']}"
        + (f" --plot-dir {_relative(plot_dir)}" if plot_dir is not None else "")
        + " --workers 2",
    ]
    if d.get("plots"):
        lines += ["", "Figures: " + ", ".join(f"`{p}`" for p in d["plots"]) + "."]
    mp = out_dir / f"{study}_summary.md"
    mp.write_text("\n".join(lines) + "\n")
    return jp, mp


def _table1() -> dict:
    from analysis.study import default_space

    return default_space().to_dict()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", required=True)
    ap.add_argument("--storage", required=True)
    ap.add_argument("--out-dir", default=str(Path(__file__).parent))
    ap.add_argument("--plot-dir", default=None)
    ap.add_argument("--workers", type=int, default=None, help="processes for the re-scoring (default 2)")
    ap.add_argument("--no-rescore", action="store_true", help="skip re-scoring at reference settings")
    a = ap.parse_args()
    paths = summarize(
        a.study,
        a.storage,
        Path(a.out_dir),
        Path(a.plot_dir) if a.plot_dir else None,
        rescore_designs=not a.no_rescore,
        workers=a.workers,
    )
    for p in paths:
        print(f"wrote {p}")


if __name__ == "__main__":
    main()
