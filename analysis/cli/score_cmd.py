"""``crawlergrip score``: simulate a design's grasp trials and print its score (the paper's eq. 11).

``crawlergrip score --design paper|FILE [--objects LIST] [--trials 4] [--workers N] [--seed S] [--json]``
runs ``trials`` trials of each object on ``workers`` processes (default all
cores) with a progress bar on stderr (when it is a terminal; ``--quiet``: none),
then prints per-object lift heights (mm) and outcomes and the three scores;
``--json`` prints the full :class:`~analysis.scoring.DesignScore` (SI: heights
in m) instead. A one-line summary goes to stderr at the end.
"""

from __future__ import annotations

import argparse
import math
import time

from analysis.cli import (
    add_design_argument,
    add_engine_argument,
    add_workers_argument,
    describe,
    resolve_engine,
    resolve_workers,
)
from analysis.progress import add_quiet_argument, finished, progress_flag

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``score`` subcommand."""
    p = sub.add_parser(
        "score", help="simulate grasp trials and score a design (eq. 11)", description=describe(__doc__)
    )
    add_design_argument(p)
    p.add_argument(
        "--objects",
        default=None,
        help="comma-separated object specs (box:WxT, cyl:D, sheet:LxT in mm, optionally @material) or "
        "sets ('paper', 'prototype': the prototype's experiments, with the paper's outcome beside the "
        "simulated one); default the paper's seven",
    )
    p.add_argument("--trials", type=int, default=4, help="trials per object (default 4)")
    add_workers_argument(p)
    p.add_argument("--seed", type=int, default=0, help="base seed (default 0)")
    add_engine_argument(p)
    p.add_argument("--json", action="store_true", help="print the result as JSON on stdout")
    p.add_argument("--out", default=None, metavar="FILE", help="also write the JSON result to this file")
    add_quiet_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Score the design and print the result; exit 0 (a design with invalid trials is a result too)."""
    from analysis.cli._output import check_output_file
    from analysis.scoring import score_design
    from tendon_model.design import named_design
    from tendon_model.errors import ArgumentError

    t0 = time.perf_counter()
    if args.out:
        check_output_file(args.out, "--out", inputs={"--design": args.design})  # before any simulation
    engine = resolve_engine(args.engine)
    design = named_design(args.design)
    from planar_sim.objects import PAPER_OBJECTS, check_fits, prototype_experiment, scenario_objects

    objects = None if args.objects is None else scenario_objects(args.objects)
    if objects is not None and not objects:
        raise ArgumentError("--objects", args.objects, "must name at least one object")

    for o in objects if objects is not None else PAPER_OBJECTS:
        check_fits(design, o)  # before any simulation: parsed, and no wider than the open hand
    n_objects = len(objects if objects is not None else PAPER_OBJECTS)
    workers = resolve_workers(args.workers, n_objects * args.trials if args.trials > 0 else None)
    s = score_design(
        design,
        objects=objects,
        trials=args.trials,
        seed=args.seed,
        workers=workers,
        progress=progress_flag(args),
        engine=engine,
    )
    if args.out:
        s.to_json(args.out)
    done = f"{n_objects * s.trials} trials of {n_objects} object(s) on {workers} worker(s)"
    if args.json:
        print(s.to_json())
        finished("score", done, time.perf_counter() - t0)
        return 0
    print(
        f"design: {args.design}   engine: {s.engine}   trials per object: {s.trials}   seed: {s.seed}   "
        f"wall time: {s.wall_time:.2f} s"
    )
    w = max(len(o.object) for o in s.objects)
    experiments = [prototype_experiment(o.object) for o in s.objects]
    if any(experiments):  # the prototype's experiments: the hardware's outcome beside the simulated ones
        e_w = max(len(e.name) for e in experiments if e)
        print(
            f"{'experiment':<{e_w}}  {'object':<{w}}  {'paper':<6}  {'mean h (mm)':>11}  simulated outcomes"
        )
        for o, e in zip(s.objects, experiments, strict=True):
            h = o.mean_lift_height
            hs = f"{1e3 * h:11.1f}" if math.isfinite(h) else f"{'invalid':>11}"
            name, paper = (e.name, e.paper_outcome) if e else ("-", "-")
            print(f"{name:<{e_w}}  {o.object:<{w}}  {paper:<6}  {hs}  {', '.join(o.outcomes)}")
    else:
        print(f"{'object':<{w}}  {'mean h (mm)':>11}  outcomes")
        for o in s.objects:
            h = o.mean_lift_height
            hs = f"{1e3 * h:11.1f}" if math.isfinite(h) else f"{'invalid':>11}"
            print(f"{o.object:<{w}}  {hs}  {', '.join(o.outcomes)}")
    if s.valid:
        print(
            f"score (eq. 11, prod(1 + h)): {s.score:.4f}   mean: {1e3 * s.mean:.1f} mm   "
            f"minimum: {1e3 * s.minimum:.1f} mm"
        )
    else:
        v = s.score_valid_trials
        print(
            f"{s.n_invalid} invalid trial(s): score undefined. From valid trials only: score {v['score']:.4f}"
        )
    finished("score", done, time.perf_counter() - t0)
    return 0
