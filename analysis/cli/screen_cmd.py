"""``crawlergrip screen``: sample the design space and rank designs by the quasi-static model.

``crawlergrip screen --samples N [--seed S] [--method sobol|lhs] [--out FILE] [--top K] [--json]``
computes the statics metrics of N sampled designs, applies the feasibility
rules, prints the failure counts per rule and the best designs (mm) and, with
``--out``, writes the table (``.csv`` or ``.parquet``, with ``FILE.meta.json``
beside it; the mm convention, every unit in the column name: ``l_D_mm``,
``k_s_N_per_mm``, ``grasp_force_min_N``, ...).
"""

from __future__ import annotations

import argparse
import json
import time

from analysis.cli import add_workers_argument, choices_metavar, describe, resolve_workers
from analysis.progress import add_quiet_argument, finished, progress_flag

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``screen`` subcommand."""
    p = sub.add_parser(
        "screen", help="screen sampled designs with the quasi-static model", description=describe(__doc__)
    )
    p.add_argument("--samples", type=int, required=True, help="number of designs to sample")
    p.add_argument("--seed", type=int, default=0, help="sampler seed (default 0)")
    p.add_argument(
        "--method",
        default="sobol",
        metavar=choices_metavar(("sobol", "lhs")),
        help="sampler of the design space (default sobol)",
    )
    p.add_argument(
        "--out", default=None, metavar="FILE", help="table to write (.csv or .parquet); default: none written"
    )
    p.add_argument("--top", type=int, default=5, help="best designs to print (default 5)")
    p.add_argument(
        "--min-grasp-force", type=float, default=20.0, help="feasibility threshold, N (default 20)"
    )
    add_workers_argument(p, "processes over chunks of designs")
    p.add_argument("--json", action="store_true", help="print summary and best designs as JSON")
    add_quiet_argument(p)
    p.set_defaults(func=run)


#: Memory per screened design, bytes: 72 in the result's arrays (measured), the design vector
#: (64), and the table it is written as; rounded up.
SCREEN_BYTES_PER_DESIGN = 300


def run(args: argparse.Namespace) -> int:
    """Screen, save, print; exit 0."""
    from pathlib import Path

    from analysis._util import check_int, check_memory, json_safe
    from analysis.cli._output import check_output_file
    from analysis.screening import METRICS_CHUNK, FeasibilityRules, screen
    from tendon_model.errors import UnknownKeyError

    t0 = time.perf_counter()
    out = Path(args.out) if args.out else None
    if out is not None and out.suffix not in (".csv", ".parquet"):
        raise UnknownKeyError("--out suffix", out.suffix, [".csv", ".parquet"])
    check_int("--top", args.top, 0)
    check_int("--samples", args.samples, 1)
    # The result's arrays, the table written from them and the sample: about 300 bytes a design.
    check_memory("--samples", args.samples, SCREEN_BYTES_PER_DESIGN, "the screened designs")
    if out is not None:
        check_output_file(out, "--out")
        check_output_file(Path(str(out) + ".meta.json"), "--out (metadata file)")
    workers = resolve_workers(args.workers, -(-args.samples // METRICS_CHUNK))  # one task per chunk
    r = screen(
        args.samples,
        seed=args.seed,
        method=args.method,
        rules=FeasibilityRules(min_grasp_force=args.min_grasp_force),
        workers=workers,
        progress=progress_flag(args),
    )
    if out is not None:
        r.save(out)
    best = r.top(args.top)
    order = r.order[: args.top]
    if args.json:
        body = {
            **r.summary(),
            "out": None if out is None else str(out),
            "top": [
                {"rank": k + 1, "objective": float(r.objective[i]), "design_mm": d.to_mm()}
                for k, (i, d) in enumerate(zip(order, best, strict=True))
            ],
        }
        print(json.dumps(json_safe(body), indent=2))
        finished("screen", f"{r.n} designs", time.perf_counter() - t0)
        return 0
    s = r.summary()
    print(
        f"{s['n']} designs (seed {r.seed}, {r.method}) in {r.wall_time:.2f} s; "
        f"feasible: {s['n_feasible']}; "
        + (f"written to {out}" if out is not None else "table not written (give --out FILE to keep it)")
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
    finished("screen", f"{r.n} designs", time.perf_counter() - t0)
    return 0
