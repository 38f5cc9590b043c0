"""``crawlergrip study show``: the record of a study (counts, best design, importances, effects).

``crawlergrip study show --study NAME [--storage URL] [--plot DIR] [--json]
[--importance fanova|mdi|ped-anova|none]``
prints the study's trial counts, its best design (mm convention) and score,
parameter importances and the rank correlations of the score with each
parameter and ratio (with bootstrap intervals); ``--plot DIR`` writes the
history, importance and effect figures; ``--json`` prints the record as JSON
(keys ``n_complete``, ``n_pruned``, ``n_failed``, ``best_value``,
``best_params`` in mm, ...).
"""

from __future__ import annotations

import argparse
import json
import math

from analysis.cli import describe

__all__ = ["register", "run_show"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``study`` subcommand with its ``show`` action."""
    p = sub.add_parser(
        "study",
        help="inspect Optuna studies (history, importances, parameter effects)",
        description=describe(__doc__),
    )
    actions = p.add_subparsers(dest="action", metavar="ACTION")
    actions.required = True
    s = actions.add_parser("show", help="counts, best design, importances and effects of a study")
    s.add_argument("--study", required=True, help="study name")
    s.add_argument("--storage", default=None, help="storage (default sqlite:///STUDY.db)")
    s.add_argument("--plot", default=None, help="write history/importances/effects PNGs to this folder")
    s.add_argument("--json", action="store_true", help="print the record as JSON")
    s.add_argument("--importance", default="fanova", help="fanova (default), mdi, ped-anova or none")
    s.add_argument("--n-boot", type=int, default=1000, help="bootstrap resamples for effect intervals")
    s.add_argument("--seed", type=int, default=0, help="seed of importance forests and bootstrap")
    s.set_defaults(func=run_show)


def _f(v: float | None, fmt: str = ".4g") -> str:
    return "-" if v is None or not math.isfinite(v) else format(v, fmt)


def run_show(args: argparse.Namespace) -> int:
    """Print the study record; exit 0."""
    from analysis.study_record import IMPORTANCE_METHODS, StudyRecord
    from tendon_model.errors import DesignError, UnknownKeyError

    if args.importance not in IMPORTANCE_METHODS:
        raise UnknownKeyError("importance method", args.importance, IMPORTANCE_METHODS)
    if args.n_boot < 0:
        raise DesignError("--n-boot", args.n_boot, "must be >= 0")
    rec = StudyRecord.load(
        args.study, args.storage, importance=args.importance, n_boot=args.n_boot, seed=args.seed
    )
    d = rec.to_dict()
    if args.plot:
        d["plots"] = [str(p) for p in rec.plot(args.plot)]
    if args.json:
        print(json.dumps(d, indent=2))
        return 0
    why = f" {d['pruned_reasons']}" if d["pruned_reasons"] else ""
    print(
        f"study {rec.study_name}: {d['n_trials']} trials: {d['n_complete']} complete, "
        f"{d['n_pruned']} pruned{why}, {d['n_failed']} failed, {d['n_running']} running, "
        f"{d['n_waiting']} waiting"
    )
    if d["best_value"] is not None:
        print(f"best: trial {d['best_trial']}, score {_f(d['best_value'])}")
        print(
            "  "
            + "  ".join(f"{k}={_f(v)}" for k, v in d["best_params"].items())
            + "   (mm; k_s N/mm; T_pt N)"
        )
    if d["importances"]:
        print(
            f"importances ({d['importance_method']}): "
            + ", ".join(f"{k} {v:.3f}" for k, v in d["importances"].items())
        )
    elif d["importance_note"]:
        print(f"importances: {d['importance_note']}")
    if d["effects"]:
        print("effects on the score (Spearman rho [95% bootstrap interval]):")
        for e in d["effects"]:
            print(
                f"  {e['feature']:<8} {_f(e['rho'], '+.2f')} [{_f(e['ci_low'], '+.2f')}, "
                f"{_f(e['ci_high'], '+.2f')}]  {e['description']}"
            )
    for p in d.get("plots", []):
        print(f"wrote {p}")
    return 0
