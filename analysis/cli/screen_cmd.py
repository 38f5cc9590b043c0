"""``crawlergrip screen``: sample the design space and rank designs by the quasi-static model.

``crawlergrip screen --samples N [--seed S] [--method sobol|lhs] --out FILE [--top K] [--json]``
computes the statics metrics of N sampled designs, applies the feasibility
rules and writes the table (``.csv`` or ``.parquet``, with ``FILE.meta.json``
beside it); it prints the failure counts per rule and the best designs (mm).
"""

from __future__ import annotations

import argparse
import json

from analysis.cli import describe

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``screen`` subcommand."""
    p = sub.add_parser(
        "screen", help="screen sampled designs with the quasi-static model", description=describe(__doc__)
    )
    p.add_argument("--samples", type=int, required=True, help="number of designs to sample")
    p.add_argument("--seed", type=int, default=0, help="sampler seed (default 0)")
    p.add_argument("--method", default="sobol", help="sobol (default) or lhs")
    p.add_argument("--out", required=True, help="table to write (.csv or .parquet)")
    p.add_argument("--top", type=int, default=5, help="best designs to print (default 5)")
    p.add_argument(
        "--min-grasp-force", type=float, default=20.0, help="feasibility threshold, N (default 20)"
    )
    p.add_argument("--workers", type=int, default=1, help="processes over chunks of designs (default 1)")
    p.add_argument("--json", action="store_true", help="print summary and best designs as JSON")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Screen, save, print; exit 0."""
    from pathlib import Path

    from analysis.screening import FeasibilityRules, screen
    from tendon_model.errors import DesignError, UnknownKeyError
    from tendon_model.io import check_output_file

    out = Path(args.out)
    if out.suffix not in (".csv", ".parquet"):
        raise UnknownKeyError("--out suffix", out.suffix, [".csv", ".parquet"])
    if args.top < 0:
        raise DesignError("--top", args.top, "must be >= 0")
    check_output_file(out, "--out")
    check_output_file(Path(str(out) + ".meta.json"), "--out (metadata file)")
    r = screen(
        args.samples,
        seed=args.seed,
        method=args.method,
        rules=FeasibilityRules(min_grasp_force=args.min_grasp_force),
        workers=args.workers,
        progress=not args.no_progress,
    )
    r.save(out)
    best = r.top(args.top)
    order = r.order[: args.top]
    if args.json:
        body = {
            **r.summary(),
            "out": str(out),
            "top": [
                {"rank": k + 1, "objective": float(r.objective[i]), "design_mm": d.to_mm()}
                for k, (i, d) in enumerate(zip(order, best, strict=True))
            ],
        }
        print(json.dumps(body, indent=2, default=str))
        return 0
    s = r.summary()
    print(
        f"{s['n']} designs (seed {r.seed}, {r.method}) in {r.wall_time:.2f} s; "
        f"feasible: {s['n_feasible']}; written to {out}"
    )
    print("failures per rule: " + ", ".join(f"{k} {v}" for k, v in s["failures"].items()))
    if best:
        names = ["l_D", "l_P", "l_M", "r_I", "R_I", "R_M", "k_s", "T_pt"]
        units = ["mm"] * 6 + ["N/mm", "N"]
        print("rank  objective  " + "  ".join(f"{n}({u})" for n, u in zip(names, units, strict=True)))
        for k, (i, d) in enumerate(zip(order, best, strict=True)):
            mm = d.to_mm()
            print(
                f"{k + 1:>4}  {r.objective[i]:9.4f}  "
                + "  ".join(f"{mm[n]:>{len(n) + len(u) + 2}.2f}" for n, u in zip(names, units, strict=True))
            )
    return 0
