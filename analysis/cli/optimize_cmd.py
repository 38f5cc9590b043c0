"""``crawlergrip optimize``: create or join an Optuna study of designs and run trials.

``crawlergrip optimize --study NAME [--storage URL] --trials N [--workers W] [--sampler tpe|cmaes|random]
[--seed S] [--warm-start FILE] [--enqueue-paper] [--timeout S] [--robust | --no-robust] [--json]``
runs ``W`` local worker processes until the study holds ``N`` budgeted trials
(complete, pruned, running or errored), whoever runs them: the same command
started on several machines against one database joins one study and shares
the budget. Storage: ``sqlite:///FILE.db`` (default ``sqlite:///NAME.db``),
``journal:PATH`` (several processes on one machine), ``postgresql://...``
(several machines). ``--robust`` scores every trial under the robust domain
randomization (each friction pair x0.7..1.3, object mass x0.8..1.2, placement
+-5 mm, drawn from the trial's seeds); the study records it and refuses a run
with another setting. See docs/study.md.
"""

from __future__ import annotations

import argparse
import json
import time

from analysis.cli import choices_metavar, describe
from analysis.progress import add_quiet_argument, finished, progress_flag
from analysis.study import PRUNERS, ROBUST_BY_DEFAULT, SAMPLERS

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``optimize`` subcommand."""
    p = sub.add_parser(
        "optimize",
        help="optimize designs with Optuna (one study, many workers/machines)",
        description=describe(__doc__),
    )
    p.add_argument("--study", required=True, help="study name (joined if it exists)")
    p.add_argument(
        "--storage",
        default=None,
        help="sqlite:///FILE.db (default sqlite:///STUDY.db), journal:PATH, postgresql://..., :memory:",
    )
    p.add_argument("--trials", type=int, required=True, help="total budgeted trials in the study (>= 1)")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="local worker processes (default: all cores of this machine, 1 for a :memory: study; "
        "at most the cores without --oversubscribe)",
    )
    p.add_argument(
        "--oversubscribe", action="store_true", help="allow more --workers than this machine has cores"
    )
    p.add_argument(
        "--sampler", default="tpe", metavar=choices_metavar(SAMPLERS), help="Optuna sampler (default tpe)"
    )
    p.add_argument(
        "--seed", type=int, default=0, help="sampler seed and scoring seed of a new study (default 0)"
    )
    p.add_argument(
        "--objects",
        default=None,
        help="comma-separated object specs (box:WxT, cyl:D, sheet:LxT in mm, optionally @material) or "
        "sets ('paper', 'prototype'); default the paper's seven",
    )
    p.add_argument("--trials-per-object", type=int, default=4, help="simulated trials per object (default 4)")
    p.add_argument(
        "--warm-start",
        default=None,
        help="enqueue designs first: a screening table (.csv/.parquet), a design file, "
        "or a JSON list of designs (mm)",
    )
    p.add_argument("--warm-start-k", type=int, default=10, help="best designs taken from a screening table")
    p.add_argument("--enqueue-paper", action="store_true", help="enqueue the paper's optimum (Table I)")
    p.add_argument(
        "--no-prune", action="store_true", help="simulate designs that fail the quasi-static rules"
    )
    p.add_argument(
        "--timeout", type=float, default=None, metavar="S", help="stop starting trials after S seconds"
    )
    p.add_argument(
        "--objective",
        default="simulation",
        metavar=choices_metavar(("simulation", "analytic")),
        help="simulation (default) or analytic (a cheap stand-in to check a storage/worker setup)",
    )
    p.add_argument(
        "--analytic-delay",
        type=float,
        default=0.0,
        metavar="S",
        help="seconds each analytic evaluation sleeps (to mimic a simulation)",
    )
    p.add_argument(
        "--heartbeat",
        type=int,
        default=30,
        metavar="S",
        help="heartbeat interval of database storages, s (0: off; default 30)",
    )
    p.add_argument(
        "--stale-after",
        type=float,
        default=None,
        metavar="S",
        help="on start, fail RUNNING trials older than this many seconds (journal, other hosts)",
    )
    p.add_argument(
        "--robust",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="robust objective: score each trial under the robust randomization (frictions x0.7..1.3 "
        "per pair, mass x0.8..1.2, placement +-5 mm); default "
        + ("on" if ROBUST_BY_DEFAULT else "off")
        + "; a study must be resumed with the setting it was created with",
    )
    p.add_argument(
        "--space",
        default=None,
        metavar="FILE",
        help="search-space file (.toml/.json, mm): any design field with bounds and a linear or log "
        "scale, or fixed; default Table I's eight (analysis/study/spaces/table1.toml) or the study's own",
    )
    p.add_argument(
        "--base-design",
        default=None,
        metavar="D",
        help="'paper' or a design file: the fields the space does not set (T_max, x_max, tip_radius, ...); "
        "default the paper's design or the study's own",
    )
    p.add_argument(
        "--objectives",
        default=None,
        metavar="A[,B]",
        help="goals to maximize: score (default), mean, minimum, precision_band[@W mm], a statics metric; "
        "two or more: a multi-objective study (Pareto front; --sampler tpe or nsga2)",
    )
    p.add_argument(
        "--pruner",
        default=None,
        metavar=choices_metavar(PRUNERS),
        help="multi-fidelity: score in stages (1 trial per object, cheapest first, then the rest) and prune "
        "with successive halving (sha) or Hyperband; NAME:MIN_RESOURCE:REDUCTION_FACTOR sets the numbers "
        "(e.g. sha:3:2); default none, or the study's own",
    )
    p.add_argument(
        "--engines",
        default=None,
        metavar="LIST",
        help="physics engines of the simulation objective, comma-separated: pymunk (default), mujoco, or "
        "pymunk,mujoco (each design scored in both; the value is the smaller of its two scores over the "
        "paper design's score in that engine)",
    )
    p.add_argument(
        "--jit",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="start the compiled trial loop in every worker (same results; default on when numba can run)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    add_quiet_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the study; print a summary; exit 0."""
    from analysis.study import AnalyticObjective, optimize
    from tendon_model.errors import ArgumentError, UnknownKeyError

    t0 = time.perf_counter()
    _check_flags(args)
    from planar_sim.objects import scenario_objects

    objects = None if args.objects is None else scenario_objects(args.objects)
    if objects is not None and not objects:
        raise ArgumentError("--objects", args.objects, "must name at least one object")
    if args.objective not in ("simulation", "analytic"):
        raise UnknownKeyError("objective", args.objective, ["simulation", "analytic"])
    kw = {}
    if args.objective == "analytic":
        kw["objective"] = AnalyticObjective(
            delay_s=args.analytic_delay,
            trials=args.trials_per_object,
            seed=args.seed,
            objects=tuple(objects) if objects else None,
        )
    if args.robust is not None:
        kw["randomize"] = args.robust
    if args.pruner is not None and args.pruner.split(":")[0] not in PRUNERS:
        raise UnknownKeyError("pruner", args.pruner, PRUNERS)
    s = optimize(
        args.study,
        storage=args.storage,
        n_trials=args.trials,
        workers=args.workers,
        sampler=args.sampler,
        seed=args.seed,
        objects=objects,
        trials_per_object=args.trials_per_object,
        warm_start=args.warm_start,
        warm_start_k=args.warm_start_k,
        enqueue_paper=args.enqueue_paper,
        prune_infeasible=not args.no_prune,
        timeout=args.timeout,
        heartbeat_interval=args.heartbeat if args.heartbeat > 0 else None,
        stale_after=args.stale_after,
        progress=progress_flag(args),
        space=args.space,
        base_design=args.base_design,
        objectives=args.objectives,
        pruner=args.pruner,
        jit=args.jit,
        engines=args.engines,
        **kw,
    )
    done = (
        f"study {s.study_name}: {s.n_complete} complete, {s.n_pruned} pruned, {s.n_failed} failed of "
        f"budget {s.n_trials} on {s.workers} worker(s)"
    )
    if args.json:
        print(json.dumps(s.to_dict(), indent=2))
        finished("optimize", done, time.perf_counter() - t0)
        return 0
    cfg = s.study.user_attrs.get("crawlergrip_config", {})
    robust = bool(cfg.get("randomization"))
    searched = ", ".join((cfg.get("search_space") or {}).get("search", {})) or "Table I"
    goals = ",".join(cfg.get("objectives") or ["score"])
    pr = (cfg.get("pruner") or {}).get("name", "none")
    print(
        f"study {s.study_name} ({s.storage}), objective {args.objective}"
        + (" (robust: randomized trials)" if robust else "")
        + f", sampler {s.sampler}, {s.workers} worker(s), {s.wall_time_s:.1f} s"
    )
    print(f"goals {goals}; pruner {pr}; searching {searched}")
    print(
        f"trials: {s.n_complete} complete, {s.n_pruned} pruned, {s.n_failed} failed, "
        f"{s.n_running} running (budget {s.n_trials}); enqueued now {s.n_enqueued}; "
        f"lost trials failed on start {s.n_stale_failed}"
    )
    if len(s.study.directions) > 1:
        front = sorted(t.number for t in s.study.best_trials)
        print(
            f"Pareto front: {len(front)} trial(s): {', '.join(map(str, front[:20]))} "
            "(crawlergrip study show draws it)"
        )
    elif s.best_value is not None:
        p = s.best_params_mm
        print(f"best: trial {s.best_trial}, score {s.best_value:.4g}")
        print("  " + "  ".join(f"{k}={p[k]:.4g}" for k in p) + "   (mm; k_s N/mm; T_pt N)")
    finished("optimize", done, time.perf_counter() - t0)
    return 0


def _check_flags(args: argparse.Namespace) -> None:
    """Refuse out-of-range numeric flags in one line naming the flag, before anything is opened."""
    import math

    from analysis.batch import default_workers
    from analysis.study import MAX_ANALYTIC_DELAY, MAX_HEARTBEAT
    from tendon_model.errors import ArgumentError

    cores = default_workers()
    if args.workers is None:
        args.workers = 1 if args.storage in (":memory:", "memory") else cores
    if args.workers < 1:
        raise ArgumentError("--workers", args.workers, "must be an integer >= 1")
    if args.workers > cores and not args.oversubscribe:
        raise ArgumentError(
            "--workers",
            args.workers,
            f"must be <= {cores}, the cores of this machine (give --oversubscribe to start more processes)",
        )
    from analysis._util import check_workers

    check_workers(args.workers, "--workers")  # at most 4 per core, even with --oversubscribe
    if not 0 <= args.heartbeat <= MAX_HEARTBEAT:
        raise ArgumentError("--heartbeat", args.heartbeat, f"must be 0 (off) or in [1, {MAX_HEARTBEAT}] s")
    if not (math.isfinite(args.analytic_delay) and 0 <= args.analytic_delay <= MAX_ANALYTIC_DELAY):
        raise ArgumentError(
            "--analytic-delay", args.analytic_delay, f"must be in [0, {MAX_ANALYTIC_DELAY:g}] s"
        )
    for flag, v in (("--stale-after", args.stale_after), ("--timeout", args.timeout)):
        if v is not None and not (math.isfinite(v) and v > 0):
            raise ArgumentError(flag, v, "must be a finite number of seconds > 0")
    if args.warm_start_k < 0:
        raise ArgumentError("--warm-start-k", args.warm_start_k, "must be >= 0 (0: every design of a list)")
