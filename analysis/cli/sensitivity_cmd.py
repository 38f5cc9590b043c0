"""``crawlergrip sensitivity``: how the statics metrics (or the simulated score) depend on the design.

``crawlergrip sensitivity --method sobol|morris|local [--metric NAME] [--samples N] [--seed S]
[--json] [--plot FILE]``. Sobol and Morris run over the paper's design space;
``--samples`` is SALib's base size N for Sobol (N * 10 evaluations) and the
number of trajectories for Morris (N * 9). ``--target score`` screens the
simulated score by Morris instead (few trajectories, batch-evaluated on
``--workers`` processes; ``--out FILE`` keeps finished designs so that a rerun
after Ctrl-C resumes). ``local`` gives the elasticities at ``--design``;
``friction`` the change of every metric per unit of ``mu_t``, ``F_sl`` and ``tau_f`` there.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from analysis.cli import (
    add_design_argument,
    add_workers_argument,
    check_figure_file,
    choices_metavar,
    describe,
    resolve_workers,
)
from analysis.progress import add_quiet_argument, finished, progress_flag

#: Memory per unit of ``--samples``, bytes: SALib's Sobol sample of N (2 D + 2) rows of D = 8
#: inputs and about 10 outputs (N x 18 x 18 doubles), Morris' of (D + 1) rows per trajectory;
#: rounded up.
_BYTES_PER_SAMPLE = {"sobol": 3000, "morris": 2000}

__all__ = ["register", "run"]

METHODS: tuple[str, ...] = ("sobol", "morris", "local", "friction")
TARGETS: tuple[str, ...] = ("metrics", "score")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``sensitivity`` subcommand."""
    p = sub.add_parser(
        "sensitivity",
        help="Sobol, Morris or local sensitivity of metrics or score",
        description=describe(__doc__),
    )
    p.add_argument(
        "--method",
        default="sobol",
        metavar=choices_metavar(METHODS),
        help="Sobol indices, Morris screening, local elasticities, or friction (metrics per unit of mu_t, "
        "F_sl, tau_f) (default sobol)",
    )
    p.add_argument(
        "--metric", action="append", default=None, help="statics metric to analyse (repeatable; default all)"
    )
    p.add_argument(
        "--target",
        default="metrics",
        metavar=choices_metavar(TARGETS),
        help="the statics metrics (default) or the simulated score (Morris only)",
    )
    p.add_argument(
        "--samples",
        type=int,
        default=None,
        help="Sobol base size N (default 512) or Morris trajectories (default 20; score: 4)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    add_design_argument(p, "design of the local method")
    p.add_argument("--trials", type=int, default=2, help="score target: trials per object (default 2)")
    p.add_argument(
        "--objects",
        default=None,
        metavar="LIST",
        help="score target: objects, comma-separated, or a named set, as score takes (default: paper's 7)",
    )
    add_workers_argument(p, "score target: worker processes")
    p.add_argument(
        "--out", default=None, metavar="FILE", help="score target: CSV of finished designs (resumable)"
    )
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--plot", default=None, metavar="FILE", help="save a plot (png, pdf, svg)")
    add_quiet_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Compute, print (table or JSON), optionally plot; exit 0."""
    from analysis import sensitivity as S
    from analysis._util import check_int, check_memory, json_safe
    from tendon_model.design import named_design
    from tendon_model.errors import ArgumentError, CrawlergripError, UnknownKeyError

    t0 = time.perf_counter()
    if args.method not in METHODS:
        raise UnknownKeyError("sensitivity method", args.method, list(METHODS))
    if args.target not in TARGETS:
        raise UnknownKeyError("sensitivity target", args.target, list(TARGETS))
    check_int("--samples", args.samples, 2, allow_none=True)
    if args.samples is not None and args.method in _BYTES_PER_SAMPLE:
        # SALib's sample and its outputs are arrays of samples x (2 D + 2) (Sobol) or x (D + 1) rows.
        check_memory("--samples", args.samples, _BYTES_PER_SAMPLE[args.method], "the sample and its outputs")
    if args.objects is not None and args.target != "score":
        raise CrawlergripError(f"--objects {args.objects} is for the score target only (add --target score)")
    if args.target == "score":
        check_int("--trials", args.trials, 1, what="trials per object and design")
    if args.plot:
        check_figure_file(args.plot, "--plot")  # outputs before any evaluation
    if args.out:
        from analysis.cli._output import check_output_file

        check_output_file(args.out, "--out", (".csv",))
    metrics = None
    if args.metric:
        valid = S.metric_names(include_flags=True)
        for m in args.metric:
            if m not in valid:
                raise UnknownKeyError("metric", m, valid)
        metrics = tuple(args.metric)
    if args.method == "friction":
        res = S.friction_sensitivity(named_design(args.design), metrics)
        if args.json:
            print(json.dumps(json_safe(res), indent=2))  # NaN (e.g. an infinite onset tension) as null
            return 0
        print("change of each metric per unit of friction (mu_t per 1, F_sl per N, tau_f per N m):")
        for k, d in res.items():
            print(f"  {k}:")
            for m, v in d.items():
                print(f"    {m:<28} {v:+.4g}")
        return 0
    if args.target == "score":
        if args.method != "morris":
            raise UnknownKeyError("method for the score target", args.method, ["morris"])
        from planar_sim.objects import scenario_objects

        objects = None if args.objects is None else scenario_objects(args.objects)
        if objects is not None and not objects:
            raise ArgumentError("--objects", args.objects, "must name at least one object")
        res = S.score_morris(
            trajectories=args.samples or 4,
            objects=objects,
            seed=args.seed,
            trials=args.trials,
            workers=resolve_workers(args.workers),
            out=args.out,
            progress=progress_flag(args),
        )
    elif args.method == "sobol":
        res = S.sobol_indices(S.MetricFunction(metrics), n=args.samples or 512, seed=args.seed)
    elif args.method == "morris":
        res = S.morris(S.MetricFunction(metrics), trajectories=args.samples or 20, seed=args.seed)
    else:
        res = S.local_sensitivity(named_design(args.design), metrics)
    if args.plot:  # a bare Figure: saving it needs no backend switch
        kw = {} if args.method == "local" else {"output": (args.metric or [None])[0]}
        ax = res.plot(**kw)
        ax.figure.savefig(args.plot, dpi=120)
        print(f"plot written to {args.plot}", file=sys.stderr)
    if args.json:
        print(json.dumps(json_safe(res.to_dict()), indent=2))
    else:
        _print_table(res, args.method)
    what = f"{args.method} sensitivity of the {'simulated score' if args.target == 'score' else 'metrics'}"
    finished("sensitivity", what, time.perf_counter() - t0)
    return 0


def _print_table(res, method: str) -> None:
    import pandas as pd

    df = res.to_dataframe()
    with pd.option_context(
        "display.width", 160, "display.max_rows", 400, "display.float_format", "{:.3g}".format
    ):
        if method == "local":
            notes = res.notes
            print("elasticities d ln(metric) / d ln(parameter):")
            defined = df.drop(index=list(notes))
            if len(defined):
                print(defined.to_string())
            w = max((len(m) for m in notes), default=0)
            for m, why in notes.items():
                print(f"{m:<{w}}  {why}")
        else:
            for o, g in df.groupby("output", sort=False):
                print(f"\n{o}:")
                print(g.drop(columns="output").to_string(index=False))
