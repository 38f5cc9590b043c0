"""``crawlergrip study show``: the record of a study (counts, best design, importances, effects).

``crawlergrip study show --study NAME [--storage URL] [--plot DIR] [--json]
[--importance fanova|mdi|ped-anova|none] [--workers W] [--no-rescore]``
prints the study's trial counts, its best design (mm convention) and score,
parameter importances and the rank correlations of the score with each
parameter and ratio (with bootstrap intervals); ``--plot DIR`` writes the
history, importance and effect figures; ``--json`` prints the record as JSON
(keys ``n_complete``, ``n_pruned``, ``n_failed``, ``best_value``,
``best_params`` in mm, ...; a multi-objective study adds ``objectives`` and
``pareto_front``: its trials with their goals and designs, and ``--plot``
draws ``pareto.png``). The study's own search space, base design and goals
are printed first.

The study's 10 best designs are re-scored at reference settings (the
recorded protocol's ``reference()``: dt/4, 5x the solver iterations; 16
trials per object, on ``--workers`` processes, default all cores) and shown as a
table against their study scores; ``best_params`` is then the best design at
reference settings, ``robust_best_params`` the one with the best worst-object
lift, and ``best_params_default_settings`` the study's own best. The results
are cached in the study, so the next ``show`` is quick; ``--no-rescore``
skips the re-scoring. See docs/study.md.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from analysis.cli import add_workers_argument, choices_metavar, describe, resolve_workers
from analysis.progress import add_quiet_argument, progress_flag
from analysis.study import IMPORTANCE_METHODS

__all__ = ["register", "run_show", "MAX_N_BOOT"]

#: Most bootstrap resamples of ``study show --n-boot``.
MAX_N_BOOT = 10_000


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``study`` subcommand with its ``show`` action."""
    p = sub.add_parser(
        "study",
        help="inspect Optuna studies (history, importances, parameter effects)",
        description="crawlergrip study ACTION: inspect an Optuna study of designs; ACTION is show "
        "(see crawlergrip study show --help).",
    )
    actions = p.add_subparsers(dest="action", metavar="ACTION")
    actions.required = True
    s = actions.add_parser(
        "show",
        help="counts, best designs (re-scored at reference settings), importances and effects",
        description=describe(__doc__),
    )
    which = s.add_mutually_exclusive_group(required=True)
    which.add_argument("--study", help="study name")
    which.add_argument(
        "--summary",
        metavar="FILE",
        help="show a study's committed summary (studies/NAME_summary.json, written by "
        "studies/summarize.py) instead of opening its storage: nothing is re-scored or drawn",
    )
    s.add_argument("--storage", default=None, help="storage (default sqlite:///STUDY.db)")
    s.add_argument(
        "--plot", default=None, metavar="DIR", help="write history/importances/effects PNGs to this folder"
    )
    s.add_argument("--json", action="store_true", help="print the record as JSON")
    s.add_argument(
        "--importance",
        default="fanova",
        metavar=choices_metavar(IMPORTANCE_METHODS),
        help="parameter-importance method (default fanova; none: skip)",
    )
    s.add_argument("--n-boot", type=int, default=1000, help="bootstrap resamples for effect intervals")
    s.add_argument("--seed", type=int, default=0, help="seed of importance forests and bootstrap")
    add_workers_argument(s, "processes for re-scoring the best designs at reference settings")
    add_quiet_argument(s)
    s.add_argument(
        "--no-rescore",
        action="store_true",
        help="do not re-score the best designs at reference settings (nor read the cache)",
    )
    s.add_argument(
        "--engines",
        default=None,
        metavar="LIST",
        help="re-score in these engines, each at its own reference settings (e.g. pymunk,mujoco: the "
        "paper design too; the best is the design with the best smallest ratio to the paper's score "
        "over the engines); default the study's own engines",
    )
    s.set_defaults(func=run_show)


def _f(v: float | None, fmt: str = ".4g") -> str:
    return "-" if v is None or not math.isfinite(v) else format(v, fmt)


def _params(p: dict) -> str:
    return "  " + "  ".join(f"{k}={_f(v)}" for k, v in p.items()) + "   (mm; k_s N/mm; T_pt N)"


def _rescore_table(rows: list[dict]) -> list[str]:
    """The re-scoring table (the record's ``rescore.table`` rows) as text lines (scores dimensionless, mm)."""
    lines = [
        f"{'rank':>4}  {'trial':>6}  {'default':>9}  {'reference':>9}  {'ratio':>6}  "
        f"{'worst object (mm)':>17}  {'invalid':>7}"
    ]
    for r in rows:
        m = r.get("reference_minimum_m")
        lines.append(
            f"{r['rank']:>4}  {r['trial']:>6}  {_f(r.get('default_score')):>9}  "
            f"{_f(r.get('reference_score')):>9}  "
            f"{_f(r.get('ratio'), '.3f'):>6}  {_f(None if m is None else 1e3 * m, '.0f'):>17}  "
            f"{int(r.get('n_invalid') or 0):>7}"
        )
    return lines


def _space_lines(config: dict) -> list[str]:
    """The study's search space, base design and goals, as printed lines (mm convention)."""
    from analysis.study._searchspace import field_unit

    sp = config.get("search_space")
    out = []
    if not sp:
        out.append("search space: Table I (the study predates recorded spaces)")
    else:
        items = []
        for k, e in (sp.get("search") or {}).items():
            scale = " log" if e.get("scale") == "log" else ""
            items.append(f"{k} [{_f(e['low'])}, {_f(e['high'])}]{scale} {field_unit(k)}")
        out.append("search space: " + "; ".join(items))
        fixed = sp.get("fixed") or {}
        if fixed:
            out.append("  fixed: " + "; ".join(f"{k} = {_f(v)} {field_unit(k)}" for k, v in fixed.items()))
    base = config.get("base_design_mm") or {}
    from tendon_model.design import GripperDesign

    paper = GripperDesign.paper_optimum().to_mm()
    changed = {k: v for k, v in base.items() if paper.get(k) != v and k not in (sp or {}).get("search", {})}
    if changed:
        out.append(
            "  base design (differs from the paper's): "
            + "; ".join(f"{k} = {_f(v)}" for k, v in changed.items())
        )
    goals = config.get("objectives") or ["score"]
    pr = config.get("pruner")
    out.append(
        f"goals: {', '.join(goals)}; pruner: "
        + (
            "none"
            if not pr
            else f"{pr['name']} (min_resource {pr['min_resource']}, "
            f"reduction_factor {pr['reduction_factor']})"
        )
    )
    return out


def _outcomes(per_object: dict) -> str:
    return "; ".join(
        f"{o} " + " ".join(f"{k} {n}" for k, n in c.items() if n) for o, c in (per_object or {}).items()
    )


_SUMMARY_KEYS = ("study_name", "n_trials", "n_complete", "config")


def read_summary(path: str, args: argparse.Namespace) -> dict:
    """A committed study summary (JSON of ``studies/summarize.py``), checked; options it can't use refused."""
    from analysis.study import StudyError

    for flag, given in (
        ("--storage", args.storage is not None),
        ("--plot", args.plot is not None),
        ("--engines", args.engines is not None),
    ):
        if given:
            raise StudyError(
                f"study show --summary: {flag} needs the study itself (--study), not its summary"
            )
    p = Path(path)
    try:
        d = json.loads(p.read_text())
    except ValueError as e:
        raise StudyError(f"--summary {p}: not a JSON study summary ({e})") from None
    missing = [k for k in _SUMMARY_KEYS if not isinstance(d, dict) or k not in d]
    if missing:
        raise StudyError(
            f"--summary {p}: not a study summary (no {', '.join(missing)}); "
            "summaries are the studies/NAME_summary.json files"
        )
    d.setdefault("rescore", {"status": "skipped", "note": "none in this summary (made before version 0.3)"})
    d.setdefault("pruned_reasons", {})
    d.setdefault("n_waiting", 0)
    d["plots"] = []  # the summary's figures are files beside it, not drawn now
    return d


def run_show(args: argparse.Namespace) -> int:
    """Print the study record; exit 0."""
    from analysis._util import check_int
    from analysis.study import StudyRecord, merge_rescore, open_study, rescore_study
    from tendon_model.errors import UnknownKeyError

    if args.importance not in IMPORTANCE_METHODS:
        raise UnknownKeyError("importance method", args.importance, IMPORTANCE_METHODS)
    # 10^4 resamples pin a 95 % interval's ends to about 1 % of its width; more only cost time
    # and memory (the resample indices are 8 bytes per resample and trial).
    check_int("--n-boot", args.n_boot, 0, MAX_N_BOOT, what="bootstrap resamples")
    if args.workers is not None:
        check_int("--workers", args.workers, 1)
    if args.summary is not None:
        d = read_summary(args.summary, args)
    else:
        if args.plot:
            from analysis.cli._output import check_output_dir

            check_output_dir(args.plot, "--plot")  # before the record is loaded and re-scored
        study = open_study(args.study, args.storage, create=False, heartbeat_interval=None)
        if args.no_rescore:
            res, note = None, "skipped (--no-rescore)"
        else:
            workers = resolve_workers(args.workers)
            res = rescore_study(study, workers=workers, progress=progress_flag(args), engines=args.engines)
            note = None
        rec = StudyRecord.from_study(
            study, storage=args.storage, importance=args.importance, n_boot=args.n_boot, seed=args.seed
        )
        d = merge_rescore(rec.to_dict(), res, note)
        if args.plot:
            d["plots"] = [str(p) for p in rec.plot(args.plot)]
    if args.json:
        print(json.dumps(d, indent=2))
        return 0
    why = f" {d['pruned_reasons']}" if d["pruned_reasons"] else ""

    print(
        f"study {d['study_name']}: {d['n_trials']} trials: {d['n_complete']} complete, "
        f"{d['n_pruned']} pruned{why}, {d['n_failed']} failed, {d['n_running']} running, "
        f"{d['n_waiting']} waiting"
        + (" (robust objective: randomized trials)" if d["config"].get("randomization") else "")
    )
    for line in _space_lines(d["config"]):
        print(line)
    if d.get("pareto_front") is not None:
        goals = d["objectives"]
        print(
            f"Pareto front ({', '.join(goals)}; all maximized): {len(d['pareto_front'])} trial(s); "
            "report one with crawlergrip report --design trial:N"
        )
        print(
            "  "
            + f"{'trial':>6}  "
            + "  ".join(f"{g:>16}" for g in goals)
            + "  design (mm; k_s N/mm; T_pt N)"
        )
        for p in sorted(d["pareto_front"], key=lambda p: -(p["values"].get(goals[0]) or -math.inf)):
            vals = "  ".join(f"{_f(p['values'].get(g)):>16}" for g in goals)
            des = " ".join(f"{k}={_f(v)}" for k, v in p["design_mm"].items())
            print(f"  {p['trial']:>6}  {vals}  {des}")
    if d.get("best_value_default_settings") is not None:
        print(
            f"best at the study's settings: trial {d['best_trial_default_settings']}, "
            f"score {_f(d['best_value_default_settings'])}"
        )
        print(_params(d["best_params_default_settings"]))
    r = d["rescore"]
    if r["status"] == "done":
        st = r["settings"]
        print(
            f"re-scored at reference settings (dt {_f(1e3 * st['dt'])} ms, {st['iterations']} iterations, "
            f"{st['trials_per_object']} trials/object, seed {st['seed']}"
            + (", randomized" if st["randomization"] else "")
            + f"): {r['n_designs']} designs, {r['n_cached']} from the cache, {r['wall_time_s']:.1f} s"
            + (f"; in {', '.join(st['engines'])} (MuJoCo at its own reference)" if st.get("engines") else "")
        )
        for line in _engine_lines(r):
            print("  " + line)
        for line in _rescore_table(r.get("table") or []):
            print("  " + line)
        if d.get("best_params_source") == "reference":
            print(
                f"best at reference settings: trial {d['best_trial']} (rank {r['best']['rank']}), "
                f"score {_f(d['best_value'])}"
            )
            print(_params(d["best_params"]))
            print("  outcomes: " + _outcomes(r["best_outcomes"]))
        rb = r["robust_best"]
        if rb is not None:
            print(
                f"robust best ({r['robust_statistic']['description']}): trial {rb['trial']} "
                f"(rank {rb['rank']}), {_f(rb['value'])}"
            )
            print(_params(d["robust_best_params"]))
            print("  outcomes: " + _outcomes(r["robust_best_outcomes"]))
    if r.get("note"):
        print(f"re-scoring: {r['note']}")
    if d.get("importances"):
        print(
            f"importances ({d['importance_method']}): "
            + ", ".join(f"{k} {v:.3f}" for k, v in d.get("importances").items())
        )
    elif d.get("importance_note"):
        print(f"importances: {d['importance_note']}")
    if d.get("effects"):
        print("effects on the score (Spearman rho [95% bootstrap interval]):")
        for e in d.get("effects"):
            print(
                f"  {e['feature']:<8} {_f(e['rho'], '+.2f')} [{_f(e['ci_low'], '+.2f')}, "
                f"{_f(e['ci_high'], '+.2f')}]  {e['description']}"
            )
    for p in d.get("plots", []):
        print(f"wrote {p}")
    return 0


def _engine_lines(rescore: dict) -> list[str]:
    """Per re-scored design its reference score in each engine and the ratio to the paper's."""
    engines = (rescore.get("settings") or {}).get("engines")
    rows = rescore.get("table") or []
    if not engines:
        return []
    head = f"{'trial':>6}  " + "  ".join(f"{e + ' (ratio)':>18}" for e in engines) + "  smallest ratio"
    out = [head]
    for r in rows:
        per = r.get("engines") or {}
        cells = [
            f"{_f((per.get(e) or {}).get('score'))} ({_f((per.get(e) or {}).get('ratio'))})".rjust(18)
            for e in engines
        ]
        out.append(f"{r['trial']:>6}  " + "  ".join(cells) + f"  {_f(r.get('reference_score'))}")
    if rows:
        per = rows[0].get("engines") or {}
        out.append(
            "paper design at the same settings: "
            + ", ".join(f"{e} {_f((per.get(e) or {}).get('paper'))}" for e in engines)
        )
    return out
